"""Figures of a motion run, from the files :func:`fmnbench.motion.report.run_and_save` wrote:
metrics over time (``metrics.csv``), the final frame (``final_graph.npz``, ``scene.npz``) and
an animation (``trajectories.npz``, ``frames.npz``, ``scene.npz``)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..core.graph import Kind
from .style import KIND_COLORS, save_figure, use_agg


def plot(out) -> list[str]:
    """Every motion figure of the run saved in ``out``; returns the paths."""
    out = Path(out)
    summary = json.loads((out / "summary.json").read_text())
    title = summary.get("title")
    paths = plot_metrics(out, title=title)
    paths += plot_final_frame(out, title=f"{title}: step {summary['steps']}")
    if summary.get("animation_steps"):
        paths += animate(out)
    return paths


def plot_metrics(out, title=None) -> list[str]:
    """Six panels over time from ``metrics.csv``: edges & components, hop efficiency (± 2 SE),
    edge churn (Jaccard / survival; Gabriel too when present), edge lengths, robots at goals and
    the smallest robot–robot distance, stage times (FMM, tree, FMN, Gabriel)."""
    from ..motion.recording import read_records_csv

    plt = use_agg()
    out = Path(out)
    c = read_records_csv(out / "metrics.csv")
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
    # the sampled estimate is on every efficiency_every-th recorded step only (NaN between)
    ok = np.isfinite(c["efficiency_hop"])
    te, e, se = t[ok], c["efficiency_hop"][ok], c["efficiency_hop_se"][ok]
    ax.plot(te, e, color="C0", marker="." if ok.sum() < len(ok) else None)
    if np.any(se > 0):
        ax.fill_between(te, e - 2 * se, e + 2 * se, color="C0", alpha=0.25, label="± 2 SE")
        ax.legend(fontsize=7)
    ax.set_ylabel("hop efficiency")
    exact = bool(np.all(se == 0))
    where = "" if ok.all() else f", on {int(ok.sum())} of {len(ok)} steps"
    ax.set_title("hop efficiency" + (" (exact)" if exact else
                                     f" (estimate, {int(c['efficiency_sources'][0])} sources"
                                     f"{where})"), fontsize=10)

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
    return save_figure(fig, out / "metrics_over_time")


def _levels(phi, k=25):
    finite = phi[np.isfinite(phi)]
    lo, hi = np.percentile(finite, [2, 98])
    return np.linspace(lo, hi, k)


def _scene(out: Path) -> dict:
    with np.load(out / "scene.npz") as z:
        return {k: z[k] for k in z.files}


def _draw_scene(ax, scene):
    gx, gy = np.meshgrid(scene["grid_x"], scene["grid_y"])
    phi = scene["grid_phi"]
    ax.contour(gx, gy, phi, levels=_levels(phi), cmap="coolwarm", linewidths=0.6, zorder=0)
    goal = scene["is_goal"]
    obs = scene["charges_xy"][~goal]
    if len(obs):
        ax.scatter(obs[:, 0], obs[:, 1], s=8, marker="s", color="firebrick", zorder=3,
                   label="obstacle charges")
    g = scene["charges_xy"][goal]
    if len(g):
        ax.scatter(g[:, 0], g[:, 1], s=90, marker="*", color="gold", edgecolors="k",
                   linewidths=0.5, zorder=4, label="goals")
    lo, hi = scene["bounds"]
    ax.set_xlim(lo, hi)
    ax.set_ylim(lo, hi)
    ax.set_aspect("equal")


def plot_final_frame(out, title=None, max_edges: int = 400_000) -> list[str]:
    """Robots (frozen ones green), potential contours, FMN edges coloured by rule."""
    from matplotlib.collections import LineCollection

    plt = use_agg()
    out = Path(out)
    with np.load(out / "final_graph.npz") as z:
        pos, frozen, edges, kinds = z["positions"], z["frozen"], z["fmn_edges"], z["fmn_kinds"]
    fig, ax = plt.subplots(figsize=(8, 8))
    _draw_scene(ax, _scene(out))
    if 0 < len(edges) <= max_edges:
        segs = pos[edges]
        for kind in Kind:
            sel = kinds == kind
            if sel.any():
                ax.add_collection(LineCollection(segs[sel], colors=KIND_COLORS[kind],
                                                 linewidths=0.3, alpha=0.8, zorder=1,
                                                 label=f"{kind.label} ({int(sel.sum())})"))
    size = max(0.5, min(8.0, 8000.0 / len(pos)))
    fz = np.asarray(frozen, dtype=bool)
    ax.scatter(pos[~fz, 0], pos[~fz, 1], s=size, color="k", zorder=2, linewidths=0,
               label=f"moving ({int((~fz).sum())})")
    ax.scatter(pos[fz, 0], pos[fz, 1], s=size, color="green", zorder=2, linewidths=0,
               label=f"at goal ({int(fz.sum())})")
    ax.legend(fontsize=7, loc="lower right", framealpha=0.9)
    if title:
        ax.set_title(title, fontsize=10)
    return save_figure(fig, out / "final_frame")


def animate(out, fps: int = 10) -> list[str]:
    """``motion.gif`` (PillowWriter) of the animated configurations the run chose, with their
    FMN edges when the run kept them (``frames.npz``), plus an MP4 beside it when ffmpeg is
    available. Returns the paths."""
    from matplotlib import animation
    from matplotlib.collections import LineCollection

    plt = use_agg()
    out = Path(out)
    steps = np.asarray(json.loads((out / "summary.json").read_text())["animation_steps"])
    with np.load(out / "trajectories.npz") as z:
        idx = np.searchsorted(z["steps"], steps)
        frames_pos = z["positions"][idx].astype(np.float64)
        frames_frz = z["frozen"][idx]
    graphs = None
    if (out / "frames.npz").exists():
        with np.load(out / "frames.npz") as z:
            graphs = {k: z[k] for k in z.files}
    n = frames_pos.shape[1]
    fig, ax = plt.subplots(figsize=(6, 6), dpi=90)
    _draw_scene(ax, _scene(out))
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
        ne = None
        if graphs is not None:
            e = graphs["edges"][graphs["edge_ptr"][i]:graphs["edge_ptr"][i + 1]]
            lc.set_segments(p[e])
            ne = len(e)
        ttl.set_text(f"step {int(steps[i])}: {int(frames_frz[i].sum())}/{n} at goals"
                     + (f", FMN {ne} edges" if ne is not None else ""))
        return sc, lc, ttl

    anim = animation.FuncAnimation(fig, draw, frames=len(steps), blit=False)
    path = out / "motion.gif"
    anim.save(path, writer=animation.PillowWriter(fps=fps))
    paths = [str(path)]
    if animation.writers.is_available("ffmpeg"):
        mp4 = path.with_suffix(".mp4")
        try:
            anim.save(mp4, writer=animation.FFMpegWriter(fps=fps))
            paths.append(str(mp4))
        except Exception:  # pragma: no cover - ffmpeg present but unusable
            pass
    plt.close(fig)
    return paths


def _twin_legend(ax, twin, loc):
    """One legend for an axis and its twinx partner."""
    h1, l1 = ax.get_legend_handles_labels()
    h2, l2 = twin.get_legend_handles_labels()
    ax.legend(h1 + h2, l1 + l2, fontsize=7, loc=loc)
