"""Walks of packets: the route a walk stands for, once its detours' loops are cut."""

from __future__ import annotations

__all__ = ["cut_loops"]


def cut_loops(walk: list) -> list:
    """``walk`` with every cycle cut out: when a vertex comes back, drop what lay between."""
    seen, out = {}, []
    for v in walk:
        if v in seen:
            del out[seen[v] + 1:]
            seen = {u: i for i, u in enumerate(out)}
        else:
            seen[v] = len(out)
            out.append(v)
    return out
