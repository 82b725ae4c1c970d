"""The peer FMM libraries (fmm2d's fmm2dpy, FMMLIB2D's pyfmmlib) in a virtual environment of
their own: fmm2dpy needs numpy < 2, fmnbench numpy >= 2 is fine, so they cannot share one.

:func:`peer_python` builds ``.bench-peers/`` at the repository root once (``pip install
"numpy<2" fmm2dpy pyfmmlib`` from the configured index) and returns its interpreter, or None
with the reason when it cannot be built (no index, no wheel for this platform). :func:`run_peer`
runs ``peer_fmm.py`` there on saved points.
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
VENV = ROOT / ".bench-peers"
PACKAGES = ("numpy<2", "fmm2dpy", "pyfmmlib")


def _python() -> Path:
    return VENV / ("Scripts/python.exe" if sys.platform == "win32" else "bin/python")


def peer_python() -> tuple[Path | None, str]:
    """(interpreter, "") when the peers' venv works, else (None, why)."""
    py = _python()
    probe = [str(py), "-c", "import fmm2dpy, pyfmmlib"]
    if py.exists() and subprocess.run(probe, capture_output=True).returncode == 0:
        return py, ""
    try:
        subprocess.run([sys.executable, "-m", "venv", str(VENV)], check=True,
                       capture_output=True)
        subprocess.run([str(py), "-m", "pip", "install", "-q", *PACKAGES], check=True,
                       capture_output=True, timeout=900)
    except (subprocess.CalledProcessError, subprocess.TimeoutExpired, OSError) as exc:
        err = getattr(exc, "stderr", b"") or b""
        last = err.decode(errors="replace").strip().splitlines()[-1:] or [str(exc)]
        return None, f"could not build {VENV.name}/ ({' '.join(PACKAGES)}): {last[0]}"
    if subprocess.run(probe, capture_output=True).returncode != 0:
        return None, f"{VENV.name}/ was built but fmm2dpy or pyfmmlib does not import"
    return py, ""


def run_peer(py: Path, which: str, x: np.ndarray, q: np.ndarray, eps: float):
    """(seconds of the call itself, potential, gradient) of peer ``which`` in the peers' venv
    (start-up and data transfer are not timed)."""
    with tempfile.TemporaryDirectory() as tmp:
        src, dst = Path(tmp) / "in.npz", Path(tmp) / "out.npz"
        np.savez(src, x=x, q=q, eps=eps)
        subprocess.run([str(py), str(Path(__file__).with_name("peer_fmm.py")), which,
                        str(src), str(dst)], check=True)
        out = np.load(dst)
        return float(out["seconds"]), out["pot"], out["grad"]
