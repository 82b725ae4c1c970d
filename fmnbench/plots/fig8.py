"""Figure 8 from saved data (``connectivity.npz``, ``summary.json``, ``animation.npz``):
network integrity in motion, one curve per connectivity-keeping method."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..core.trialdata import load_npz
from .style import save_figure, use_agg

METHOD_STYLE = {"none": {"color": "0.45", "ls": "-"},
                "tether": {"color": "tab:blue", "ls": "-", "lw": 2.2},
                "ji-egerstedt": {"color": "tab:orange", "ls": "--"},
                "lambda2": {"color": "tab:green", "ls": "-."}}
METHOD_LABEL = {"none": "none (plain motion)", "tether": "tether (ours, harmonic charges)",
                "ji-egerstedt": "Ji-Egerstedt tension", "lambda2": "lambda_2 gradient (central)"}


def plot(out) -> list[str]:
    out = Path(out)
    files = plot_connectivity(out)
    if (out / "animation.npz").exists():
        files += animate(out)
    return files


def plot_connectivity(out: Path) -> list[str]:
    plt = use_agg()
    d = load_npz(out / "connectivity.npz")
    summary = json.loads((out / "summary.json").read_text())
    methods, scenarios = summary["methods"], summary["scenarios"]
    r = summary["range"]
    fig, axes = plt.subplots(len(scenarios), 3, figsize=(15, 4.3 * len(scenarios)),
                             squeeze=False)
    for s, name in enumerate(scenarios):
        a0, a1, a2 = axes[s]
        for m in methods:
            st = {"lw": 1.5, **METHOD_STYLE.get(m, {})}
            conn = d[f"udg_connected__{m}__{s}"].mean(axis=0)
            goal = d[f"at_goal_fraction__{m}__{s}"].mean(axis=0)
            lam = np.median(d[f"lambda2__{m}__{s}"], axis=0)
            steps = np.arange(len(conn))
            a0.plot(goal, conn, label=METHOD_LABEL.get(m, m), **st)
            a0.plot(goal[-1:], conn[-1:], "o", color=st["color"])
            a1.plot(steps, goal, **st)
            a2.plot(steps, np.maximum(lam, 1e-5), **st)
        a0.set_xlabel("robots at a goal (mean over runs)")
        a0.set_ylabel(f"share of runs with UDG({r:g}) connected")
        a0.set_ylim(-0.05, 1.05)
        a0.set_title(f"{name}: connectivity against goal progress (dot: last step)", fontsize=10)
        a1.set_xlabel("step")
        a1.set_ylabel("robots at a goal (mean over runs)")
        a1.set_title("goal progress over time", fontsize=10)
        a2.set_xlabel("step")
        a2.set_ylabel("lambda_2 of the weighted UDG Laplacian (median)")
        a2.set_yscale("log")
        a2.set_title("algebraic connectivity (1e-5 drawn for 0: disconnected)", fontsize=10)
        for ax in axes[s]:
            ax.grid(alpha=0.3)
        a0.legend(fontsize=8, loc="lower left")
    fig.suptitle(f"Network integrity in motion: {summary['robots']} robots, radio range R = "
                 f"{r:g}, {summary['steps']} steps of dt = {summary['dt']}, {summary['runs']} "
                 f"seeded runs per scenario (same start for every method)", fontsize=11)
    fig.tight_layout()
    return save_figure(fig, out / "fig8")


def animate(out: Path, fps: int = 8, max_frames: int = 60) -> list[str]:
    """``fig8.gif``: the first run of the animated scenario, one panel per method; robots in
    UDG(R)'s largest component blue, robots cut off from it red."""
    from matplotlib import animation

    from ..motion.connectivity import components, udg_pairs

    plt = use_agg()
    a = load_npz(out / "animation.npz")
    summary = json.loads((out / "summary.json").read_text())
    methods, r = summary["methods"], summary["range"]
    lo, hi = a["bounds"]
    n_steps = len(a[f"positions__{methods[0]}"])
    frames = np.unique(np.linspace(0, n_steps - 1, min(max_frames, n_steps)).round().astype(int))
    fig, axes = plt.subplots(1, len(methods), figsize=(4 * len(methods), 4.4), squeeze=False)
    axes = axes[0]
    goals = a["charges_xy"][a["is_goal"]]
    obstacles = a["charges_xy"][~a["is_goal"]]

    # static layers drawn once; each frame only moves the robots and recolours them
    # (clearing and redrawing every panel per frame cost most of reproduce fig8 --quick)
    robots, titles = {}, {}
    for ax, m in zip(axes, methods, strict=True):
        ax.scatter(obstacles[:, 0], obstacles[:, 1], marker="x", s=8, c="0.6", lw=0.8)
        ax.scatter(goals[:, 0], goals[:, 1], marker="*", s=120, c="gold", edgecolors="k",
                   zorder=3)
        robots[m] = ax.scatter(np.zeros(0), np.zeros(0), s=4)
        titles[m] = ax.set_title("", fontsize=9)
        ax.set_xlim(lo, hi)
        ax.set_ylim(lo, hi)
        ax.set_aspect("equal")
        ax.set_xticks([])
        ax.set_yticks([])
    blue, red = np.array([0.12, 0.47, 0.71, 1.0]), np.array([0.84, 0.15, 0.16, 1.0])
    head = fig.suptitle("", fontsize=10)

    def draw(k):
        step = frames[k]
        for m in methods:
            x = a[f"positions__{m}"][step].astype(np.float64)
            n_c, lab = components(len(x), udg_pairs(x, r))
            big = lab == np.argmax(np.bincount(lab))
            robots[m].set_offsets(x)
            robots[m].set_facecolor(np.where(big[:, None], blue, red))
            robots[m].set_edgecolor("none")
            titles[m].set_text(f"{m}: {n_c} component{'s' if n_c > 1 else ''}, "
                               f"{int((~big).sum())} cut off")
        head.set_text(f"{summary['scenarios'][summary.get('gif_scenario', 1)]}, first run, "
                      f"step {step}: UDG({r:g}) largest component blue, cut off red; goals "
                      f"gold stars, obstacle charges grey crosses")

    anim = animation.FuncAnimation(fig, draw, frames=len(frames), blit=False)
    path = out / "fig8.gif"
    anim.save(path, writer=animation.PillowWriter(fps=fps))
    plt.close(fig)
    return [str(path)]
