"""Run a bench script with ``fmnbench`` imported from another checkout (e.g. ``git archive``
of an older commit), for before/after timings in alternating processes. ``PYTHONPATH`` alone
does not do it in a ``make install`` environment: the editable install's import hook comes
before it.

    python bench/with_checkout.py DIR bench/bench_stable_rebuild.py --n 100000 --cpu-stages
"""

from __future__ import annotations

import runpy
import sys
from pathlib import Path


def main():
    if len(sys.argv) < 3:
        raise SystemExit("usage: python bench/with_checkout.py DIR SCRIPT [ARGS...]")
    src = str(Path(sys.argv[1]).resolve())
    if not (Path(src) / "fmnbench" / "__init__.py").is_file():
        raise SystemExit(f"Error: {src} holds no fmnbench package")
    sys.meta_path[:] = [f for f in sys.meta_path if "editable" not in repr(f).lower()
                        and "editable" not in type(f).__module__.lower()]
    sys.path.insert(0, src)
    import fmnbench

    if not str(Path(fmnbench.__file__).resolve()).startswith(src):
        raise SystemExit(f"Error: fmnbench came from {fmnbench.__file__}, not {src}")
    script = sys.argv[2]
    sys.argv = sys.argv[2:]
    runpy.run_path(script, run_name="__main__")


if __name__ == "__main__":
    main()
