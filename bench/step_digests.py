"""Digests (SHA-256) of motion steps and of FMM and FMN calls, to compare a version of the
simulation step with another bit for bit (run it on both, diff the outputs; e.g. with
``PYTHONPATH`` on a ``git archive`` of the other commit).

    python bench/step_digests.py [--n 3000,100000] [--steps 5]

Per case one digest over every step's positions, potential, forces, FMN edges and kinds and
the tree's arrays (order, boxes, ranges, adjacency): the shipped scenario with the default
parameters, robots as charges, eps 0.5e-6, the stable FMN (hysteresis 0.25) and gradient
dynamics; then ``fb.fmm`` (sources as targets at eps 0.5e-3 and 0.5e-6, separate targets at
0.5e-9, the loop kernels at eps 1e-15) and ``fb.fmn`` on uniform and lattice points.
"""

from __future__ import annotations

import argparse
import hashlib

import numpy as np

_TREE_FIELDS = ("vertex_order", "extra_order", "level", "ix", "iy", "children", "skip",
                "vertex_start", "vertex_end", "adjacent_ptr", "adjacent_idx")


def _update(h, *arrays):
    for a in arrays:
        h.update(np.ascontiguousarray(a).tobytes())


def motion_digest(n: int, steps: int, **params) -> str:
    from fmnbench.motion.scenario import load_scenario, scenario_robots
    from fmnbench.motion.simulation import MotionParams, Simulation

    sc = load_scenario()
    sim = Simulation(sc, scenario_robots(sc, 1, n), MotionParams(**params))
    h = hashlib.sha256()
    for _ in range(steps):
        r = sim.evaluate()
        t = r.graph.meta["tree"]
        _update(h, r.positions, r.phi, r.force, r.graph.edges, r.graph.kinds,
                *(getattr(t, f) for f in _TREE_FIELDS))
        sim.advance(r.force)
    return h.hexdigest()[:16]


def call_digests() -> dict:
    import fmnbench as fb

    rng = np.random.default_rng(5)
    out = {}
    x, q = rng.uniform(-1, 1, (100000, 2)), rng.normal(size=100000)
    for eps in (0.5e-3, 0.5e-6):
        r = fb.fmm(x, q, eps=eps)
        out[f"fmm self eps {eps:g}"] = (r.potential, r.gradient)
    c = np.concatenate([rng.normal(0, 0.01, (3000, 2)), rng.uniform(-1, 1, (2000, 2))])
    r = fb.fmm(c, np.ones(len(c)), eps=1e-15)
    out["fmm loop kernels eps 1e-15"] = (r.potential, r.gradient)
    r = fb.fmm(c, np.ones(len(c)), targets=rng.uniform(-2, 2, (20000, 2)), eps=0.5e-9)
    out["fmm targets eps 5e-10"] = (r.potential, r.gradient)
    lattice = np.stack(np.meshgrid(np.arange(100), np.arange(100)), -1).reshape(-1, 2) * 0.01
    for name, pts in (("uniform", rng.uniform(-1, 1, (50000, 2))), ("lattice", lattice)):
        g = fb.fmn(pts)
        out[f"fmn {name}"] = (g.edges, g.kinds)
    digests = {}
    for name, arrays in out.items():
        h = hashlib.sha256()
        _update(h, *arrays)
        digests[name] = h.hexdigest()[:16]
    return digests


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", default="3000,100000")
    ap.add_argument("--steps", type=int, default=5)
    args = ap.parse_args()
    cases = (("default", {}), ("robots as charges", dict(robots_repel=True, robot_charge=1e-4)),
             ("eps 0.5e-6", dict(eps=0.5e-6)), ("stable FMN h 0.25", dict(hysteresis=0.25)),
             ("gradient, leaf 4", dict(mode="gradient", leaf_size=4)))
    for n in (int(float(s)) for s in args.n.split(",")):
        for name, params in cases:
            print(f"motion N={n} {name}: {motion_digest(n, args.steps, **params)}")
    for name, d in call_digests().items():
        print(f"{name}: {d}")


if __name__ == "__main__":
    main()
