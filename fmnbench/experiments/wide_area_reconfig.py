"""Reconfiguration times of ``fmnbench routing``: measured per failure set while the study
runs, and summarised from its saved arrays.

* :func:`inter_domain_times`: after a failure set, the incremental update of the border graph
  and exit tables (:mod:`fmnbench.routing.border_update`, as the state did it) and, timed
  here, the from-scratch rebuild of the same tables (:mod:`fmnbench.routing.border_tables`);
* :func:`single_link_times`: every inter-domain link of the set failed alone (wall and CPU);
* :func:`local_times`, :func:`inter_times`: the summary fields ``reconfig_local_*`` and
  ``reconfig_inter_*``.
"""

from __future__ import annotations

import time

import numpy as np


def inter_domain_times(wa, state, failed) -> tuple[float, float]:
    """(the incremental update of the border graph and of every exit table that changed,
    serially: ``state``'s; the from-scratch rebuild of the same tables, timed here) after the
    failure set ``failed`` (0 for both where no link between domains failed)."""
    from ..routing.border_tables import border_tables

    idx = wa.link_indices(failed)
    if state.border is None or not np.isin(idx, wa.cross).any():
        return 0.0, 0.0
    inter = state.border.border_seconds + float(state.border.local_seconds.sum())
    t0 = time.perf_counter()
    border_tables(wa, np.setdiff1d(wa.cross, idx), np.ones(len(wa), bool))
    return inter, time.perf_counter() - t0


def single_link_times(wa, failed) -> list[tuple[float, float]]:
    """The reconfiguration after each inter-domain link of ``failed`` alone (the border
    graph's update and every exit table that changed, serially): (wall, CPU) seconds each
    (CPU time: what a loaded machine disturbs least)."""
    from ..routing.border_update import border_base

    if wa.domain_metric != "border":
        return []
    base = border_base(wa)
    out = []
    for k in np.intersect1d(wa.link_indices(failed), wa.cross).tolist():
        c0, t0 = time.process_time(), time.perf_counter()
        base.tables(np.array([k]))
        out.append((time.perf_counter() - t0, time.process_time() - c0))
    return out


def local_times(local: np.ndarray) -> dict:
    """Median, 95th percentile and max of the reconfiguration time of every domain that had
    work to do (a failed link in it or on one of its exits), over the failure sets."""
    busy = local[local > 0]
    if not busy.size:
        return {"reconfig_local_s_median": None, "reconfig_local_s_p95": None,
                "reconfig_local_s_max": None, "reconfig_local_count": 0}
    return {"reconfig_local_s_median": float(np.median(busy)),
            "reconfig_local_s_p95": float(np.percentile(busy, 95)),
            "reconfig_local_s_max": float(busy.max()), "reconfig_local_count": int(busy.size)}


def inter_times(single: np.ndarray, cpu: np.ndarray, whole: np.ndarray,
                 scratch: np.ndarray) -> dict:
    """Reconfiguration after inter-domain failures: one link at a time (wall: median, p95,
    max, the fraction within 1 ms; CPU: median, max, fraction) and whole failure sets (median,
    max; from scratch too)."""
    out = {"reconfig_inter_single_count": int(single.size),
           "reconfig_inter_single_cpu_share_within_1ms": (float((cpu <= 1e-3).mean())
                                                          if cpu.size else None)}
    for name, v in (("single", single), ("single_cpu", cpu), ("set", whole[whole > 0]),
                    ("set_scratch", scratch[scratch > 0])):
        has = bool(v.size)
        out[f"reconfig_inter_{name}_s_median"] = float(np.median(v)) if has else None
        out[f"reconfig_inter_{name}_s_max"] = float(v.max()) if has else None
    out["reconfig_inter_single_s_p95"] = (float(np.percentile(single, 95)) if single.size
                                          else None)
    out["reconfig_inter_single_share_within_1ms"] = (float((single <= 1e-3).mean()) if single.size
                                                 else None)
    return out
