"""Figure 1 from saved data (``fig1_data.npz``): (L) the scenario, (R) its quad-tree."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .style import save_figure, use_agg

#: Drawn length of every force arrow (arrows show the direction, not the speed).
ARROW = 0.045


class SavedTree:
    """The parts of a QuadTree the drawing needs, rebuilt from saved arrays."""

    def __init__(self, leaf_rects, root):
        self._rects = np.asarray(leaf_rects)
        self.root_center = np.asarray(root[:2])
        self.root_side = float(root[2])

    def leaf_rectangles(self):
        return self._rects


def draw_leaves(ax, rects, color="0.6", lw=0.5):
    from matplotlib.collections import PatchCollection
    from matplotlib.patches import Rectangle

    boxes = [Rectangle((x0, y0), x1 - x0, y1 - y0) for x0, y0, x1, y1 in rects]
    ax.add_collection(PatchCollection(boxes, facecolor="none", edgecolor=color, linewidth=lw,
                                      zorder=0))


def draw_charges(ax, xy, q, kind, size=18):
    """Goals blue, obstacles red; opacity proportional to |q| relative to the largest of
    its kind (at least 0.25 so that small charges stay visible)."""
    from matplotlib.colors import to_rgba

    for k, color, label in ((0, "blue", "goal (q < 0)"), (1, "red", "obstacle (q > 0)")):
        sel = kind == k
        if not sel.any():
            continue
        a = np.abs(q[sel]) / np.abs(q[sel]).max()
        rgba = np.array([to_rgba(color, 0.25 + 0.75 * v) for v in a])
        sizes = size * (0.6 + 2.4 * a) if k == 0 else np.full(sel.sum(), size * 0.6)
        ax.scatter(xy[sel, 0], xy[sel, 1], s=sizes, c=rgba, linewidths=0, zorder=3, label=label)


def plot(out) -> list[str]:
    plt = use_agg()

    out = Path(out)
    d = dict(np.load(out / "fig1_data.npz"))
    robots, grad = d["robots"], d["grad"]
    v = -grad
    norm = np.linalg.norm(v, axis=1, keepdims=True)
    v = np.where(norm > 0, v / np.where(norm > 0, norm, 1), 0)
    fig, axes = plt.subplots(1, 2, figsize=(12, 6))
    ax = axes[0]
    draw_charges(ax, d["charges_xy"], d["charges_q"], d["charge_kind"])
    arrows = ax.quiver(robots[:, 0], robots[:, 1], v[:, 0], v[:, 1], color="black",
                       angles="xy", scale_units="xy", scale=1 / ARROW, width=0.0022,
                       headwidth=3.5, zorder=2)
    # a key arrow instead of a legend entry (a quiver's legend handle is a plain bar)
    ax.quiverkey(arrows, 0.045, 0.165, 1.0, r"robot and direction of $-\nabla\phi$ "
                 "(one length for all: direction only)", labelpos="E", coordinates="axes",
                 fontproperties={"size": 8})
    ax.set_xlim(-1.02, 1.02)
    ax.set_ylim(-1.02, 1.02)
    ax.set_aspect("equal")
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.set_title(f"Scenario: {len(robots)} robots, {int((d['charge_kind'] == 0).sum())} goal and "
                 f"{int((d['charge_kind'] == 1).sum())} obstacle charges", fontsize=10)
    ax.legend(loc="lower left", fontsize=8, framealpha=0.9)
    ax = axes[1]
    draw_leaves(ax, d["leaf_rects"])
    ax.scatter(robots[:, 0], robots[:, 1], s=3, color="black", linewidths=0, zorder=2,
               label="robot (tree vertex)")
    ext = d["charge_kind"] >= 0
    ax.scatter(d["charges_xy"][ext, 0], d["charges_xy"][ext, 1], s=5, color="tab:purple",
               linewidths=0, zorder=2, label="charge (extra point)" if d["ambient_in_tree"]
               else "charge (not in tree)")
    s = d["summary"]
    ax.set_title(f"Quad-tree: {int(s[0])} leaves, depth {int(s[1])}, leaf size {int(s[2])}",
                 fontsize=10)
    ax.set_aspect("equal")
    lo = d["root"][:2] - d["root"][2] / 2
    hi = d["root"][:2] + d["root"][2] / 2
    ax.set_xlim(min(lo[0], -1) - 0.02, max(hi[0], 1) + 0.02)
    ax.set_ylim(min(lo[1], -1) - 0.02, max(hi[1], 1) + 0.02)
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.legend(loc="lower left", fontsize=8, framealpha=0.9)
    fig.tight_layout()
    return save_figure(fig, out / "fig1")
