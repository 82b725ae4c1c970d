"""Efficiency timings: fmnbench (Taichi) vs networkx vs scipy.sparse.csgraph, side by side.

Graph: RGG(r) on N uniform points in [-1, 1]^2 (default N = 1000, r = 0.14, about 7000 edges),
points drawn with numpy.random.default_rng(SeedSequence(seed)).

"first" is the first call in this process (for fmnbench it includes Taichi start-up and kernel
compilation or offline-cache load); "warm" is the median of --repeat further calls (networkx:
--nx-repeat, scipy: --repeat / 3), the methods of a metric called in turn, round after round, so
that load from other processes hits them alike (the load averages are printed: the
multi-threaded kernels lose more to other processes than the single-threaded baselines). Speed-ups
are warm(baseline) / warm(fmnbench). Every method's value is printed so the runs can be checked
against each other. For the Euclidean metric the 4-ary-heap Dijkstra kernel (the fallback for
graphs with a very large longest / shortest edge ratio) is timed next to the default Dial
bucket-queue kernel. Set FMNBENCH_THREADS=1 to compare with a single CPU thread.

    python bench/bench_efficiency.py [--n 1000] [--r 0.14] [--seed 0] [--repeat 15]
"""

import argparse
import os
import time

import numpy as np


def timed_interleaved(methods):
    """``methods``: list of ``(fn, repeat)``. Calls each once (the "first" time), then runs
    rounds in which every method still short of its ``repeat`` warm calls is called once, so
    that a change in the machine's load hits all methods alike. Returns, per method,
    ``(value, first, median warm)``."""
    values, firsts = [], []
    for fn, _ in methods:
        t0 = time.perf_counter()
        values.append(fn())
        firsts.append(time.perf_counter() - t0)
    warm = [[] for _ in methods]
    for r in range(max(rep for _, rep in methods)):
        for (fn, rep), ts in zip(methods, warm):
            if r < rep:
                t0 = time.perf_counter()
                fn()
                ts.append(time.perf_counter() - t0)
    return [
        (v, f, float(np.median(ts)) if ts else float("nan"))
        for v, f, ts in zip(values, firsts, warm)
    ]


def scipy_efficiency(graph, weighted):
    from scipy.sparse.csgraph import shortest_path

    n = graph.n_nodes
    d = shortest_path(
        graph.to_scipy(weighted=weighted), method="D", directed=False, unweighted=not weighted
    )
    with np.errstate(divide="ignore"):
        inv = 1.0 / d
    inv[~np.isfinite(inv)] = 0.0
    return float(inv.sum() / (n * (n - 1)))


def heap_kernel_efficiency(graph):
    """Euclidean efficiency with the Dial kernel switched off (heap fallback)."""
    from fmnbench.metrics import path_efficiency as metrics

    saved = metrics._DIAL_MAX_BUCKETS
    metrics._DIAL_MAX_BUCKETS = 0
    try:
        return metrics.efficiency(graph, "euclidean")
    finally:
        metrics._DIAL_MAX_BUCKETS = saved


def taichi_threads():
    """The CPU thread count Taichi runs with (None if it cannot be read)."""
    try:
        import taichi as ti

        return ti.lang.impl.current_cfg().cpu_max_num_threads
    except Exception:  # noqa: BLE001 - informational only
        return None


def _load():
    """The machine's load averages (other processes slow the multi-threaded kernels more than
    the single-threaded baselines, so the speed-ups shrink under load)."""
    try:
        return tuple(round(x, 2) for x in os.getloadavg())
    except OSError:
        return None


def networkx_euclidean(G, n):
    import networkx as nx

    total = 0.0
    for s, lengths in nx.all_pairs_dijkstra_path_length(G, weight="length"):
        total += sum(1.0 / d for t, d in lengths.items() if t != s)
    return total / (n * (n - 1))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=1000)
    ap.add_argument("--r", type=float, default=0.14)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--repeat", type=int, default=15)
    ap.add_argument("--nx-repeat", type=int, default=3, help="warm repeats for networkx")
    args = ap.parse_args()

    import networkx as nx

    from fmnbench.core import runtime
    from fmnbench.graphs import proximity as baselines
    from fmnbench.metrics import path_efficiency as metrics

    rng = np.random.default_rng(np.random.SeedSequence(args.seed))
    pts = rng.uniform(-1.0, 1.0, (args.n, 2))
    g = baselines.rgg(pts, args.r)
    G = g.to_networkx()
    print(f"graph {g.name}: N={g.n_nodes}, E={g.n_edges}, components={metrics.n_components(g)}")
    print(f"taichi settings: {runtime.settings()}, os.cpu_count()={os.cpu_count()}")

    load0 = _load()
    rows = []
    for metric in ("hop", "euclidean"):
        methods = [("fmnbench (taichi)", lambda m=metric: metrics.efficiency(g, m), args.repeat)]
        if metric == "euclidean":
            methods.append(("fmnbench heap", lambda: heap_kernel_efficiency(g), args.repeat))
        if metric == "hop":
            methods.append(("networkx", lambda: nx.global_efficiency(G), args.nx_repeat))
        else:
            methods.append(("networkx", lambda: networkx_euclidean(G, g.n_nodes), args.nx_repeat))
        methods.append(
            (
                "scipy csgraph",
                lambda m=metric: scipy_efficiency(g, m == "euclidean"),
                args.repeat // 3 or 1,
            )
        )
        results = timed_interleaved([(fn, rep) for _, fn, rep in methods])
        ours = results[0][2]
        for (name, _, _), res in zip(methods, results):
            rows.append((metric, name, *res, res[2] / ours))

    print()
    print(f"load average (1, 5, 15 min) at the start: {load0}, at the end: {_load()}")
    env_threads = os.environ.get("FMNBENCH_THREADS")
    print(f"taichi CPU threads: {taichi_threads()} (FMNBENCH_THREADS={env_threads})")
    print(
        f"{'metric':<10} {'method':<18} {'value':>18} {'first ms':>10} {'warm ms':>10} "
        f"{'warm / ours':>12}"
    )
    for metric, method, value, first, warm, ratio in rows:
        print(
            f"{metric:<10} {method:<18} {value:>18.15f} {first * 1e3:>10.1f} "
            f"{warm * 1e3:>10.2f} {ratio:>11.1f}x"
        )


if __name__ == "__main__":
    main()
