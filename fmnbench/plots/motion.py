"""Figures of a motion run: metrics over time, the final frame, and an animation."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .drawing import save_figure


def _columns(records) -> dict:
    if isinstance(records, dict):
        return {k: np.asarray(v, dtype=float) for k, v in records.items()}
    keys = records[0].keys() if records else ()
    return {k: np.array([float(r[k]) for r in records]) for k in keys}


def plot_metrics(records, path_stem, title=None) -> list[str]:
    """Six panels over time: edges & components, hop efficiency (± 2 SE), edge churn
    (Jaccard / survival; Gabriel too when present), edge lengths, robots at goals and the smallest
    robot–robot distance, stage times (FMM, tree, FMN, Gabriel)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    c = _columns(records)
    t = c["step"]
    fig, axes = plt.subplots(2, 3, figsize=(14, 7.5), constrained_layout=True)
    ax = axes[0, 0]
    ax.plot(t, c["n_edges"], color="C0", label="FMN edges")
    if np.isfinite(c.get("gabriel_edges", np.array([np.nan]))).any():
        ax.plot(t, c["gabriel_edges"], color="m", label="Gabriel edges")
    ax.set_ylabel("edges")
    ax2 = ax.twinx()
    ax2.step(t, c["components_paper"], where="post", color="C3", lw=0.8,
             label="components (paper rules 1-3)")
    ax2.step(t, c["n_components"], where="post", color="k", lw=0.8, ls="--",
             label="components (with bridges)")
    ax2.set_ylabel("components")
    _twin_legend(ax, ax2, "best")
    ax.set_title("size and connectivity", fontsize=10)

    ax = axes[0, 1]
    e, se = c["efficiency_hop"], c["efficiency_hop_se"]
    ax.plot(t, e, color="C0")
    if np.any(se > 0):
        ax.fill_between(t, e - 2 * se, e + 2 * se, color="C0", alpha=0.25, label="± 2 SE")
        ax.legend(fontsize=7)
    ax.set_ylabel("hop efficiency")
    exact = bool(np.all(se == 0))
    ax.set_title("hop efficiency" + (" (exact)" if exact else
                                     f" (estimate, {int(c['efficiency_sources'][0])} sources)"),
                 fontsize=10)

    ax = axes[0, 2]
    ax.plot(t, c["edge_jaccard"], color="C0", label="FMN Jaccard")
    ax.plot(t, c["edge_survival"], color="C0", ls="--", label="FMN survival")
    if np.isfinite(c.get("gabriel_jaccard", np.array([np.nan]))).any():
        ax.plot(t, c["gabriel_jaccard"], color="m", label="Gabriel Jaccard")
        ax.plot(t, c["gabriel_survival"], color="m", ls="--", label="Gabriel survival")
    ax.set_ylim(0, 1.02)
    ax.set_ylabel("vs previous step")
    ax.legend(fontsize=7)
    ax.set_title("edge churn", fontsize=10)

    ax = axes[1, 0]
    ax.plot(t, c["edge_mean"], label="mean edge")
    ax.plot(t, c["edge_max"], label="longest edge")
    ax.set_yscale("log")
    ax.set_ylabel("length")
    ax.legend(fontsize=7)
    ax.set_title("edge lengths", fontsize=10)

    ax = axes[1, 1]
    ax.plot(t, c["at_goal_fraction"], color="C2", label="fraction at goals")
    ax.set_ylim(0, 1.02)
    ax.set_ylabel("fraction at goals")
    ax2 = ax.twinx()
    ax2.semilogy(t, np.maximum(c["min_robot_distance"], 1e-300), color="C1",
                 label="min robot–robot distance")
    ax2.set_ylabel("min distance")
    _twin_legend(ax, ax2, "center right")
    ax.set_title("progress and spacing", fontsize=10)

    ax = axes[1, 2]
    for key, lab in (("fmm_s", "FMM (excl. tree)"), ("tree_s", "quad-tree"),
                     ("fmn_s", "FMN from tree"), ("gabriel_s", "Delaunay+Gabriel")):
        if key in c and np.isfinite(c[key]).any():
            ax.semilogy(t, c[key] * 1e3, label=lab, lw=0.9)
    ax.set_ylabel("ms")
    ax.legend(fontsize=7)
    ax.set_title("stage times per step", fontsize=10)
    for a in axes.ravel():
        a.set_xlabel("step")
    if title:
        fig.suptitle(title, fontsize=11)
    out = save_figure(fig, path_stem)
    plt.close(fig)
    return out


def potential_grid(ambient, bounds=None, n: int = 160, eps: float = 0.5e-6):
    """``(X, Y, phi)`` of the ambient charges on an ``n x n`` grid over ``bounds``."""
    lo, hi = bounds if bounds is not None else (ambient.bounds or (-1.0, 1.0))
    xs = np.linspace(lo, hi, n)
    X, Y = np.meshgrid(xs, xs)
    phi = ambient.phi(np.column_stack([X.ravel(), Y.ravel()]), eps=eps).reshape(X.shape)
    return X, Y, phi


def _levels(phi, k=25):
    finite = phi[np.isfinite(phi)]
    lo, hi = np.percentile(finite, [2, 98])
    return np.linspace(lo, hi, k)


def _draw_scene(ax, ambient, grid, bounds):
    X, Y, phi = grid
    ax.contour(X, Y, phi, levels=_levels(phi), cmap="coolwarm", linewidths=0.6, zorder=0)
    obs = ambient.obstacles
    if len(obs):
        ax.scatter(obs[:, 0], obs[:, 1], s=8, marker="s", color="firebrick", zorder=3,
                   label="obstacle charges")
    g = ambient.goals
    if len(g):
        ax.scatter(g[:, 0], g[:, 1], s=90, marker="*", color="gold", edgecolors="k",
                   linewidths=0.5, zorder=4, label="goals")
    lo, hi = bounds
    ax.set_xlim(lo, hi)
    ax.set_ylim(lo, hi)
    ax.set_aspect("equal")


def plot_final_frame(ambient, positions, frozen, graph, path_stem, title=None, grid=None,
                     max_edges: int = 400_000) -> list[str]:
    """Robots (frozen ones green), potential contours, FMN edges coloured by rule."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import LineCollection

    from ..graph import KIND_COLORS, KIND_NAMES

    bounds = ambient.bounds or _bounds_of(positions)
    grid = grid if grid is not None else potential_grid(ambient, bounds)
    fig, ax = plt.subplots(figsize=(8, 8))
    _draw_scene(ax, ambient, grid, bounds)
    pos = np.asarray(positions)
    if graph is not None and 0 < graph.n_edges <= max_edges:
        segs = pos[graph.edges]
        for code, name in enumerate(KIND_NAMES):
            sel = graph.kinds == code if graph.kinds is not None else slice(None)
            if np.any(sel):
                ax.add_collection(LineCollection(segs[sel], colors=KIND_COLORS[name],
                                                 linewidths=0.3, alpha=0.8, zorder=1,
                                                 label=f"{name} ({int(np.sum(sel))})"))
    size = max(0.5, min(8.0, 8000.0 / len(pos)))
    fz = np.asarray(frozen, dtype=bool)
    ax.scatter(pos[~fz, 0], pos[~fz, 1], s=size, color="k", zorder=2, linewidths=0,
               label=f"moving ({int((~fz).sum())})")
    ax.scatter(pos[fz, 0], pos[fz, 1], s=size, color="green", zorder=2, linewidths=0,
               label=f"at goal ({int(fz.sum())})")
    ax.legend(fontsize=7, loc="lower right", framealpha=0.9)
    if title:
        ax.set_title(title, fontsize=10)
    out = save_figure(fig, path_stem)
    plt.close(fig)
    return out


def _bounds_of(pos):
    lo, hi = float(np.min(pos)), float(np.max(pos))
    pad = 0.05 * max(hi - lo, 1e-9)
    return lo - pad, hi + pad


def animate(ambient, trajectory_npz, path, max_frames: int = 100, fps: int = 10,
            edges: bool | None = None, eps: float = 0.5e-3, grid=None) -> list[str]:
    """GIF (PillowWriter) of the recorded frames, at most ``max_frames`` of them evenly spaced,
    plus an MP4 beside it when ffmpeg is available. With ``edges`` (default: N <= 5000) each
    frame shows its FMN, rebuilt from the stored (float32) positions. Returns the paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib import animation
    from matplotlib.collections import LineCollection

    path = Path(path)
    with np.load(trajectory_npz) as z:
        steps = z["steps"]
        idx = np.unique(np.linspace(0, len(steps) - 1, min(max_frames, len(steps))).round()
                        .astype(int))
        frames_pos = z["positions"][idx].astype(np.float64)
        frames_frz = z["frozen"][idx]
        steps = steps[idx]
    n = frames_pos.shape[1]
    edges = (n <= 5000) if edges is None else edges
    bounds = ambient.bounds or _bounds_of(frames_pos)
    grid = grid if grid is not None else potential_grid(ambient, bounds)
    fig, ax = plt.subplots(figsize=(6, 6), dpi=90)
    _draw_scene(ax, ambient, grid, bounds)
    lc = LineCollection([], colors="tab:blue", linewidths=0.3, alpha=0.6, zorder=1)
    ax.add_collection(lc)
    size = max(0.5, min(6.0, 6000.0 / n))
    sc = ax.scatter(frames_pos[0, :, 0], frames_pos[0, :, 1], s=size, c="k", zorder=2,
                    linewidths=0)
    ttl = ax.set_title("", fontsize=9)
    colors = np.array([[0, 0, 0, 1], [0, 0.6, 0, 1]], dtype=float)

    def draw(i):
        p = frames_pos[i]
        sc.set_offsets(p)
        sc.set_color(colors[frames_frz[i].astype(int)])
        if edges:
            from ..network import fmn

            g = fmn(p, eps=eps)
            lc.set_segments(p[g.edges])
            ne = g.n_edges
        else:
            ne = None
        ttl.set_text(f"step {int(steps[i])}: {int(frames_frz[i].sum())}/{n} at goals"
                     + (f", FMN {ne} edges" if ne is not None else ""))
        return sc, lc, ttl

    anim = animation.FuncAnimation(fig, draw, frames=len(idx), blit=False)
    out = []
    path.parent.mkdir(parents=True, exist_ok=True)
    anim.save(path, writer=animation.PillowWriter(fps=fps))
    out.append(str(path))
    if animation.writers.is_available("ffmpeg"):
        mp4 = path.with_suffix(".mp4")
        try:
            anim.save(mp4, writer=animation.FFMpegWriter(fps=fps))
            out.append(str(mp4))
        except Exception:  # pragma: no cover - ffmpeg present but unusable
            pass
    plt.close(fig)
    return out


def _twin_legend(ax, twin, loc):
    """One legend for an axis and its twinx partner."""
    h1, l1 = ax.get_legend_handles_labels()
    h2, l2 = twin.get_legend_handles_labels()
    ax.legend(h1 + h2, l1 + l2, fontsize=7, loc=loc)
