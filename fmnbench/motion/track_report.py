"""``fmnbench track`` as a run: open the trajectories, run the families, save what the figures
are drawn from.

:func:`track_and_save` writes to its output folder

* ``frames.csv``: one row per processed frame and family (:data:`track_run.FIELDS`);
* ``summary.json``: per family the means of :func:`track_run.summarize`, the frame count,
  the agents seen and ``notes`` (every documented handling of the input, with its count);
* ``track.npz``: per-frame arrays ``<quantity>_<family>`` and the Kaplan-Meier curves
  (``km_t_<family>``, ``km_s_<family>``), and the animation's frames (positions, ids and the
  first family's edges of at most ``animation_frames`` processed frames, evenly spaced,
  kept as the run goes: memory bounded whatever the file's length);
* ``provenance.json``.
"""

from __future__ import annotations

import csv
import math
import time
from pathlib import Path

import numpy as np

from ..core.results import atomic_path, save_npz, write_json, write_provenance
from . import track_run
from .trajectories import open_trajectories

PER_FRAME = ("agents", "edges", "survival", "jaccard", "range_violation", "components",
             "eff_per_edge", "build_s")


class AnimationFrames:
    """At most ``limit`` frames, evenly spaced over a stream of unknown length: every
    ``stride``-th frame is kept, and when ``limit`` are held every other one is dropped and the
    stride doubled."""

    def __init__(self, limit: int):
        self.limit = int(limit)
        self.stride = 1
        self.kept = []  # (index, frame number, ids, xy, edges)

    def wants(self, k) -> bool:
        """Whether :meth:`offer` would keep the ``k``-th frame."""
        return self.limit > 0 and not k % self.stride

    def offer(self, k, fr, edges):
        if not self.wants(k):
            return
        self.kept.append((k, fr.frame, fr.ids, fr.xy, np.asarray(edges, np.int32)))
        if len(self.kept) >= max(self.limit, 2):
            self.kept = self.kept[::2]
            self.stride *= 2

    def arrays(self) -> dict:
        if not self.kept:
            return {}
        counts = np.array([len(f[2]) for f in self.kept], np.int64)
        ecounts = np.array([len(f[4]) for f in self.kept], np.int64)
        return dict(anim_frame=np.array([f[1] for f in self.kept], np.int64),
                    anim_ptr=np.concatenate([[0], np.cumsum(counts)]),
                    anim_ids=np.concatenate([f[2] for f in self.kept]),
                    anim_xy=np.concatenate([f[3] for f in self.kept]),
                    anim_edge_ptr=np.concatenate([[0], np.cumsum(ecounts)]),
                    anim_edges=np.concatenate([f[4] for f in self.kept]).reshape(-1, 2))


def track_and_save(path, out, fmt="auto", columns=None, scale=1.0, every=1, frames=None,
                   families=("fmn", "gabriel", "delaunay"), stable=None, range_r=None,
                   eps=0.5e-3, leaf_size=None, use_charges=True, animation_frames=60,
                   progress=None, workers=1, on_workers=None) -> dict:
    """Run ``fmnbench track`` (module docstring); returns the summary. ``workers``: cores
    for the plain families (:func:`track_run.run_track`; the files are the same whatever
    the count, but for the timing columns)."""
    out = Path(out)
    if range_r is not None and not (math.isfinite(range_r) and range_r > 0):
        raise ValueError(f"--range must be a finite number > 0; got {range_r}")
    fams = track_run.check_families(families, range_r, stable)
    out.mkdir(parents=True, exist_ok=True)
    traj = open_trajectories(path, fmt, columns, scale, every, frames, workdir=out)
    extra = traj.extra * traj.scale if (use_charges and traj.extra is not None) else None
    if extra is not None:
        traj.notes["ambient charges from the file shape the FMN trees (as in fmnbench "
                   "motion)"] += len(extra)
    anim = AnimationFrames(animation_frames)

    def on_frame(k, fr, graphs):
        if anim.wants(k):  # (a graph measured in a worker is made only then)
            anim.offer(k, fr, graphs[fams[0]].edges)
        if progress is not None:
            progress(k, fr)

    # rows go to frames.csv as they come; only their numbers are kept (compactly) for the
    # summary and the figures
    numeric = [q for q in track_run.FIELDS if q != "family"]
    kept = {f: [] for f in fams}
    t0 = time.perf_counter()
    with atomic_path(out / "frames.csv") as tmp, open(tmp, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(track_run.FIELDS)

        def on_row(row):
            w.writerow([_fmt(row[q]) for q in track_run.FIELDS])
            kept[row["family"]].append(tuple(row[q] for q in numeric))

        result = track_run.run_track(traj, fams, range_r=range_r, eps=eps,
                                     leaf_size=leaf_size, extra=extra, on_frame=on_frame,
                                     on_row=on_row, workers=workers, on_workers=on_workers)
    wall = time.perf_counter() - t0
    per_frame = {f: dict(zip(numeric, np.array(kept[f], np.float64).reshape(-1, len(numeric)).T))
                 for f in fams}
    arrays = {}
    for f in fams:
        for q in PER_FRAME:
            arrays[f"{q}_{f}"] = per_frame[f][q]
        arrays[f"frame_{f}"] = per_frame[f]["frame"].astype(np.int64)
        life = result["lifetimes"][f]
        arrays[f"km_t_{f}"], arrays[f"km_s_{f}"] = life["km_t"], life["km_s"]
    arrays.update(anim.arrays())
    save_npz(out / "track.npz", **arrays)
    summary = {
        "file": str(path), "format": traj.fmt, "families": list(fams),
        "frames": result["frames"], "agents_seen": result["agents_seen"], "range_r": range_r,
        "wall_s": wall, "frames_per_s": result["frames"] / wall if wall > 0 else None,
        # without the first frame (Taichi compilation) and the reading before it
        "frames_per_s_warm": (float((result["frames"] - 1) / result["frame_s"][1:].sum())
                              if result["frames"] > 1 and result["frame_s"][1:].sum() > 0
                              else None),
        "per_family": track_run.summarize(per_frame, result["lifetimes"], fams),
        "notes": dict(traj.notes),
        "animation_family": fams[0],
    }
    write_json(out / "summary.json", summary)
    write_provenance(out, config=dict(file=str(path), format=fmt, columns=columns, scale=scale,
                                      every=every, frames=frames, families=list(fams),
                                      stable=stable, range_r=range_r, eps=eps,
                                      leaf_size=leaf_size, use_charges=use_charges,
                                      workers=workers),
                     stage="track")
    return summary


def _fmt(v):
    if isinstance(v, float):
        return "nan" if math.isnan(v) else repr(v)
    return v
