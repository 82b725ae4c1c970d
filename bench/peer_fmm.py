"""Run one peer FMM (fmm2d or pyfmmlib) on points saved by bench_fmm.py; runs inside the peers'
own virtual environment (fmm2dpy needs numpy < 2), so it imports nothing from fmnbench.

    python peer_fmm.py {fmm2d,pyfmmlib} IN.npz OUT.npz

IN.npz holds ``x`` (N, 2), ``q`` (N,) and ``eps``; OUT.npz gets ``seconds`` (the call only),
``pot`` (N,) and ``grad`` (N, 2), in the peer's own convention (sum of q log r).
"""

import sys
import time

import numpy as np


def run_fmm2d(x, q, eps):
    import fmm2dpy

    t = time.perf_counter()
    out = fmm2dpy.rfmm2d(eps=eps, sources=np.asfortranarray(x.T), charges=q, pg=2)
    return time.perf_counter() - t, out.pot, out.grad.T


def run_pyfmmlib(x, q, eps):
    import pyfmmlib

    # FMMLIB2D's precision flag: iprec = k gives about 0.5 * 10^(-3k) (iprec 2: 0.5e-6)
    iprec = max(-2, min(5, int(round(-np.log10(eps / 0.5) / 3))))
    n = len(x)
    t = time.perf_counter()
    out = pyfmmlib.lfmm2dparttarg(
        iprec, np.asfortranarray(x.T), 1, q.astype(complex), 0, np.zeros(n, complex),
        np.zeros((2, n)), 1, 1, 0, 0, np.zeros((2, 1)), 0, np.zeros(1, complex), 0,
        np.zeros((2, 1), complex), 0, np.zeros((3, 1), complex))
    dt = time.perf_counter() - t
    if out[0] != 0:
        raise RuntimeError(f"pyfmmlib ier={out[0]}")
    return dt, out[1].real, out[2].T.real


def main():
    which, src, dst = sys.argv[1:4]
    data = np.load(src)
    fn = {"fmm2d": run_fmm2d, "pyfmmlib": run_pyfmmlib}[which]
    seconds, pot, grad = fn(data["x"], data["q"], float(data["eps"]))
    np.savez(dst, seconds=seconds, pot=pot, grad=grad)


if __name__ == "__main__":
    main()
