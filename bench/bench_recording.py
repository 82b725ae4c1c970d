"""What recording a motion step costs, against the step itself, in one run.

    python bench/bench_recording.py [--sizes 1e5,1e6] [--steps 6] [--run-steps 32]
                                    [--sources 200] [--no-old] [--no-run]

On a loaded machine wall times mean little; the CPU-time columns (process CPU seconds, all
threads) give the same ratios where the parallel parts scale alike.

Part 1, per recorded metric (interleaved with the steps, medians over the warm steps): the
simulation step (FMM + tree + FMN, ``step_s``), the dynamics' update (``advance``), the CSR
build, the sampled hop efficiency per source (the per-source BFS, and the bit-parallel
``efficiency(graph, sources=...)`` for the old cost at ``--sources``), components, the
closest pair; the edge pass (lengths, their min and max, the churn) the old way (edge keys,
churn by keys, the length kernel, numpy's min / max) and the new (one kernel,
``edge_lengths_shared``), and the trajectory frame the old way (memmaps, copied into the npz
at the end) and the new (streamed into the npz), each pair in the same step.

Part 2, the run a user gets: ``run_motion`` with the motion config's defaults (trajectory
written to a temporary folder, like ``fmnbench motion``), wall and CPU time per configuration,
against the median ``step_s`` of a bare loop over the same configurations; target <= 1.5x.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from common import table, timed  # noqa: E402


def _cpu(fn, *args):
    """(result, process CPU seconds of the call)."""
    c = time.process_time()
    out = fn(*args)
    return out, time.process_time() - c


def _old_lengths_churn(g, prev_keys, n):
    """The recorded step's edge pass before issue 19f: edge keys, churn by keys, the length
    kernel, numpy's min and max."""
    from fmnbench.metrics.step_sampling import edge_length_array
    from fmnbench.motion.linkstats import churn, edge_keys

    keys = edge_keys(g.edges, n)
    ch = churn(prev_keys, keys)
    lengths = edge_length_array(g)
    return keys, ch, float(lengths.min()), float(lengths.max())


class _MemmapFrames:
    """The trajectory store before issue 19f: frames into ``np.memmap`` files, copied into
    the npz at the end (``np.savez``), the memmaps removed."""

    def __init__(self, directory, n_frames, n):
        from numpy.lib.format import open_memmap

        self.dir = Path(directory)
        self.pos = open_memmap(self.dir / "p.npy", mode="w+", dtype=np.float32,
                               shape=(n_frames, n, 2))
        self.frz = open_memmap(self.dir / "f.npy", mode="w+", dtype=np.bool_,
                               shape=(n_frames, n))
        self.k = 0

    def write(self, step, positions, frozen):
        self.pos[self.k] = positions
        self.frz[self.k] = frozen
        self.k += 1

    def close(self, path, **extra):
        self.pos.flush()
        self.frz.flush()
        np.savez(path, positions=self.pos[:self.k], frozen=self.frz[:self.k], **extra)
        names = [self.pos.filename, self.frz.filename]
        del self.pos, self.frz
        for f in names:
            os.remove(f)


def parts(n: int, steps: int, sources: int, old: bool):
    from fmnbench.metrics import path_efficiency as M
    from fmnbench.metrics.step_sampling import (
        HopSampler,
        edge_length_array,
        edge_lengths_shared,
        min_pair_distance,
    )
    from fmnbench.motion.recording import efficiency_sample
    from fmnbench.motion.scenario import load_scenario, scenario_robots
    from fmnbench.motion.simulation import MotionParams, Simulation
    from fmnbench.motion.trajectory_writer import TrajectoryWriter

    sc = load_scenario()
    sim = Simulation(sc, scenario_robots(sc, 0, n), MotionParams())
    sample = efficiency_sample(n, sources, 0)
    few = sample[: max(2, sources // 10)]
    rows = {k: [] for k in ("step", "advance", "csr", "bfs/src", "old/src", "components",
                            "closest", "edges old", "edges new", "frame old", "frame new",
                            "cpu step", "cpu record", "cpu bfs/src", "cpu edges old",
                            "cpu edges new")}
    prev = prev_keys = None
    tmp = tempfile.TemporaryDirectory()
    (Path(tmp.name) / "old").mkdir()
    writers = {"frame old": _MemmapFrames(Path(tmp.name) / "old", steps + 1, n),
               "frame new": TrajectoryWriter(Path(tmp.name) / "new", steps + 1, n)}
    close_s = {}
    for k in range(steps + 1):
        (res, dt), c_step = _cpu(timed, sim.evaluate)
        g = res.graph
        c0 = time.process_time()
        h, t_csr = timed(HopSampler, g)
        _, t_few = timed(h.efficiency, few)
        _, t_cc = timed(h.n_components)
        lengths, t_len = timed(edge_length_array, g)
        _, t_cp = timed(min_pair_distance, res.positions, float(lengths.min()),
                        g.meta.get("tree"))
        c_rec = time.process_time() - c0
        # the edge pass, old and new, interleaved (the old one's keys are its next churn's)
        (out_old, t_eo), c_eo = _cpu(timed, _old_lengths_churn, g, prev_keys, n)
        prev_keys = out_old[0]
        (out_new, t_en), c_en = _cpu(timed, edge_lengths_shared, g, prev)
        prev = g.edges
        assert out_new[1:3] == out_old[2:4]
        if k and out_new[3] != out_old[1]["kept"]:
            raise AssertionError("the fused churn differs from the old one")
        t_fr = {}
        for name, w in writers.items():
            _, t_fr[name] = timed(w.write, k, res.positions, sim.frozen)
        _, c_src = _cpu(h.source_sums, few)
        t_old = float("nan")
        if old and k == steps:
            _, t_old = timed(M.efficiency, g, "hop", sources=sample)
        _, t_adv = timed(sim.advance, res.force)
        if k == 0:
            continue  # compilation
        for key, v in zip(rows, (dt, t_adv, t_csr, t_few / len(few), t_old / len(sample), t_cc,
                                 t_cp, t_eo, t_en, t_fr["frame old"], t_fr["frame new"],
                                 c_step, c_rec, c_src / len(few), c_eo, c_en)):
            rows[key].append(v)
    extra = dict(final_positions=sim.x, charges_xy=sc.charges_xy)
    for name, w in writers.items():
        _, close_s[name] = timed(w.close, Path(tmp.name) / f"{name[6:]}.npz", **extra)
    tmp.cleanup()
    med = {k: statistics.median(v) if k != "old/src" else v[-1] for k, v in rows.items()}
    for name in writers:  # the close, per frame, in the frame's column
        med[name] += close_s[name] / (steps + 1)
    return med


def user_run(n: int, steps: int):
    """Wall and CPU seconds per configuration of ``run_motion`` with the config's defaults
    (trajectory written, as the CLI does) and of the bare loop (evaluate + advance) over the
    same configurations, with the median ``step_s`` (evaluate alone) of the bare loop."""
    from fmnbench.motion.recording import run_motion
    from fmnbench.motion.scenario import load_scenario, scenario_robots
    from fmnbench.motion.simulation import MotionParams, Simulation, load_motion_config

    cfg = load_motion_config(robots=n, steps=steps)
    sc = load_scenario(cfg["scenario_path"])
    params = MotionParams.from_config(cfg)
    x0 = scenario_robots(sc, cfg["seed"], n)
    sim = Simulation(sc, x0, params)
    step_w, step_c = [], []
    w0, c0 = time.perf_counter(), time.process_time()
    for k in range(steps + 1):
        (res, w), c = _cpu(timed, sim.evaluate)
        step_w.append(w)
        step_c.append(c)
        if k < steps:
            sim.advance(res.force)
    bare = ((time.perf_counter() - w0) / (steps + 1), (time.process_time() - c0) / (steps + 1))
    with tempfile.TemporaryDirectory() as tmp:  # compile the recording's kernels first
        run_motion(sc, x0, params, steps=2, seed=cfg["seed"], trajectory_dir=tmp)
    with tempfile.TemporaryDirectory() as tmp:
        w0, c0 = time.perf_counter(), time.process_time()
        run = run_motion(sc, x0, params, steps=steps, record_every=cfg["record_every"],
                         seed=cfg["seed"], efficiency_exact_max=cfg["efficiency_exact_max"],
                         efficiency_sources=cfg["efficiency_sources"],
                         efficiency_every=cfg["efficiency_every"], trajectory_dir=tmp)
        rec = ((time.perf_counter() - w0) / (steps + 1), (time.process_time() - c0) / (steps + 1))
    in_run = statistics.median(run.step_seconds[1:])  # step_s as the CLI's metrics.csv has it
    return cfg, (statistics.median(step_w), statistics.median(step_c)), bare, rec, in_run


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", default="1e5,1e6")
    ap.add_argument("--steps", type=int, default=6, help="steps of part 1")
    ap.add_argument("--run-steps", type=int, default=32,
                    help="steps of part 2 (the last configuration always gets the estimate, "
                         "so short runs overstate the per-step cost)")
    ap.add_argument("--sources", type=int, default=200)
    ap.add_argument("--no-old", action="store_true", help="skip the bit-parallel BFS timing")
    ap.add_argument("--no-run", action="store_true", help="skip part 2")
    ap.add_argument("--no-parts", action="store_true", help="skip part 1")
    ap.add_argument("--threads", type=int, default=None)
    args = ap.parse_args()
    import fmnbench as fb

    fb.configure(threads=args.threads)
    sizes = [int(float(s)) for s in args.sizes.split(",")]
    rows = []
    for n in sizes if not args.no_parts else ():
        med = parts(n, args.steps, args.sources, not args.no_old)
        step = med["step"]
        rows.append([f"{n:.0e}"] + [f"{med[k] * 1e3:.2f}" for k in med]
                    + [f"{med['bfs/src'] / step:.4f}"])
    if rows:
        print("per recorded step, ms (medians over warm steps; old/src: bit-parallel BFS, "
              f"{args.sources} sources, one call; cpu: process CPU ms, cpu record: csr + "
              f"{max(2, args.sources // 10)} sources + components + lengths + closest; edges "
              "old: edge keys + churn + length kernel + numpy min/max, edges new: "
              "edge_lengths_shared; frame old: memmap write + the npz copy at close, per "
              "frame; frame new: TrajectoryWriter, streamed, its close per frame included)")
        table(rows, ["N", "step", "advance", "csr", "bfs/src", "old/src", "components",
                     "closest", "edges old", "edges new", "frame old", "frame new", "cpu step",
                     "cpu record", "cpu bfs/src", "cpu edges old", "cpu edges new",
                     "bfs/src / step"])
    if args.no_run:
        return
    out = []
    for n in sizes:
        cfg, step, bare, rec, in_run = user_run(n, args.run_steps)
        out.append([f"{n:.0e}", cfg["efficiency_sources"], cfg["efficiency_every"]]
                   + [f"{x * 1e3:.1f}" for x in (step[0], in_run, bare[0], rec[0])]
                   + [f"{rec[0] / step[0]:.2f}"]
                   + [f"{x * 1e3:.1f}" for x in (step[1], bare[1], rec[1])]
                   + [f"{rec[1] / step[1]:.2f}"])
    print(f"\nrun_motion, {args.run_steps} steps, the config's defaults: wall / CPU ms per "
          "configuration; step: median step_s (evaluate) of a bare loop; in run: median "
          "step_s of the recorded run (its metrics.csv); bare: evaluate + advance (the first, "
          "compiling step included); recorded: the whole run (after a 2-step run that "
          "compiles the recording's kernels); ratio recorded / step (target <= 1.5)")
    table(out, ["N", "sources", "every", "step", "in run", "bare", "recorded", "ratio",
                "cpu step", "cpu bare", "cpu recorded", "cpu ratio"])


if __name__ == "__main__":
    main()
