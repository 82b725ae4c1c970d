"""Hostile inputs at extreme scales (issue 12): no crash, no silent garbage.

* properties: exact rescaling by 2**k (k in [-1000, 1000]) and exact translations give the same
  trees and edge sets and exactly scaled lengths; the FMM's potential shifts by
  k log 2 times the interacting charge and its gradient scales by 2**-k;
* regressions for each input the hostile review found (crashes, collinear fallbacks at 3e150
  and 9e-302, NaN at 1e300, wrapped-around leaf sizes, eps = 1e-300, wrong error types);
* subprocess runs of every input that once ended in a signal: the process must exit normally.
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
import time
import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import fmnbench as fb
from fmnbench.core import validate
from fmnbench.core.validate import PrecisionWarning, frame_of
from fmnbench.graphs.proximity import emst_edges

GRID = 2.0**-20  # the points' grid: exact under 2**k (|k| <= 1000) and grid translations

# ---- strategies -------------------------------------------------------------------------------


@st.composite
def grid_points(draw, min_n=2, max_n=70):
    """Points on the 2**-20 grid in [-1, 1]^2: uniform, with duplicates, collinear, or a tight
    cluster plus far points (all exactly representable after 2**k and grid translations)."""
    n = draw(st.integers(min_n, max_n))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    kind = draw(st.sampled_from(["uniform", "duplicates", "collinear", "cluster", "lattice"]))
    a = rng.integers(-(2**20), 2**20 + 1, (n, 2))
    if kind == "duplicates":
        a = a[rng.integers(0, max(1, n // 3), n)]
    elif kind == "collinear":
        a[:, 1] = a[:, 0] // 2 + 7
    elif kind == "cluster":
        m = max(n - 3, 1)
        a[:m] = a[0] + rng.integers(-3, 4, (m, 2))
    elif kind == "lattice":  # cocircular quadruples everywhere
        a = rng.integers(-4, 5, (n, 2)) * 2**17
    return a * GRID


exponents = st.integers(-1000, 1000)
# Grid translations, small (near the origin) and large (the frame shifts the box to a corner).
shifts = st.tuples(st.integers(-(2**32), 2**32), st.integers(-(2**32), 2**32),
                   st.sampled_from([1, 2**18])).map(lambda t: np.array(t[:2]) * t[2] * GRID)

#: Examples per property (ROBUST_EXAMPLES=400 for a longer local search).
EXAMPLES = int(os.environ.get("ROBUST_EXAMPLES", "40"))
FAST = settings(max_examples=EXAMPLES, deadline=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


def _same_tree(a, b):
    for f in ("level", "ix", "iy", "vertex_order", "vertex_start", "vertex_end", "children"):
        np.testing.assert_array_equal(getattr(a, f), getattr(b, f), err_msg=f)


def _quiet(fn, *args, **kwargs):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PrecisionWarning)
        return fn(*args, **kwargs)


# ---- properties: exact rescaling and translation -------------------------------------------


@FAST
@given(grid_points(), exponents, st.sampled_from([1, 3, 10]))
def test_tree_and_fmn_identical_under_rescaling(p, k, leaf):
    s = 2.0**k
    t0, t1 = fb.quadtree(p, leaf_size=leaf), fb.quadtree(p * s, leaf_size=leaf)
    _same_tree(t0, t1)
    if np.ptp(p, axis=0).max() > 0:  # (coincident points get a root of side 1)
        assert t1.root_side == t0.root_side * s
    g0, g1 = fb.fmn(p, leaf_size=leaf), fb.fmn(p * s, leaf_size=leaf)
    np.testing.assert_array_equal(g0.edges, g1.edges)
    np.testing.assert_array_equal(g0.kinds, g1.kinds)
    np.testing.assert_array_equal(g0.lengths() * s, g1.lengths())
    np.testing.assert_array_equal(g1.points, p * s)  # the caller's coordinates
    r = float(np.median(g0.lengths())) if g0.n_edges else 0.1
    np.testing.assert_array_equal(fb.restrict(g0, r).edges, fb.restrict(g1, r * s).edges)


@FAST
@given(grid_points(), shifts, st.sampled_from([1, 4]))
def test_tree_and_fmn_identical_under_translation(p, shift, leaf):
    q = p + shift
    assert np.array_equal(q - shift, p)  # the translation is exact
    _same_tree(fb.quadtree(p, leaf_size=leaf), fb.quadtree(q, leaf_size=leaf))
    g0, g1 = fb.fmn(p, leaf_size=leaf), fb.fmn(q, leaf_size=leaf)
    np.testing.assert_array_equal(g0.edges, g1.edges)
    np.testing.assert_array_equal(g0.kinds, g1.kinds)


@FAST
@given(grid_points(), exponents)
def test_baselines_identical_under_rescaling(p, k):
    s = 2.0**k
    q = p * s
    for fn in (fb.delaunay, fb.gabriel):
        np.testing.assert_array_equal(_quiet(fn, p).edges, _quiet(fn, q).edges)
    ct = _quiet(fb.connectivity_threshold, p)
    assert _quiet(fb.connectivity_threshold, q) == ct * s
    r = ct if ct > 0 else 0.25
    g0, g1 = fb.rgg(p, r), fb.rgg(q, r * s)
    np.testing.assert_array_equal(g0.edges, g1.edges)
    np.testing.assert_array_equal(fb.restrict(g0, r / 2).edges, fb.restrict(g1, r / 2 * s).edges)


@FAST
@given(grid_points(), shifts)
def test_baselines_identical_under_translation(p, shift):
    q = p + shift
    for fn in (fb.delaunay, fb.gabriel):
        np.testing.assert_array_equal(_quiet(fn, p).edges, _quiet(fn, q).edges)
    ct = _quiet(fb.connectivity_threshold, p)
    assert _quiet(fb.connectivity_threshold, q) == ct
    r = ct if ct > 0 else 0.25
    np.testing.assert_array_equal(fb.rgg(p, r).edges, fb.rgg(q, r).edges)


@settings(max_examples=EXAMPLES, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.floats(-1, 1, allow_nan=False), min_size=4, max_size=120), exponents)
def test_fmn_and_delaunay_identical_under_rescaling_any_floats(xs, k):
    # arbitrary doubles (not a grid); tiny values snapped to 0 so that p * 2**k stays exact
    p = np.array(xs[: len(xs) // 2 * 2]).reshape(-1, 2)
    p[np.abs(p) < 2.0**-20] = 0.0
    s = 2.0**k
    np.testing.assert_array_equal(fb.fmn(p, leaf_size=2).edges, fb.fmn(p * s, leaf_size=2).edges)
    np.testing.assert_array_equal(_quiet(fb.delaunay, p).edges, _quiet(fb.delaunay, p * s).edges)


def _coincident(p, q, targets=None):
    t = p if targets is None else targets
    return np.array([q[(p == x).all(axis=1)].sum() for x in t])


@settings(max_examples=max(EXAMPLES * 3 // 4, 1), deadline=None,
          suppress_health_check=[HealthCheck.too_slow])
@given(grid_points(min_n=2, max_n=60), exponents, st.integers(0, 2**32 - 1), st.booleans())
def test_fmm_scales_exactly(p, k, seed, separate):
    rng = np.random.default_rng(seed)
    q = rng.normal(size=len(p))
    s = 2.0**k
    targets = rng.integers(-(2**20), 2**20, (7, 2)) * GRID if separate else None
    targets = np.concatenate([targets, p[:2]]) if separate else None  # two on sources
    ts = None if targets is None else targets * s
    r0 = fb.fmm(p, q, targets=targets, leaf_size=3)
    r1 = fb.fmm(p * s, q, targets=ts, leaf_size=3)
    interacting = q.sum() - _coincident(p, q, targets)
    want = r0.potential + k * math.log(2.0) * interacting
    tol = 1e-12 * (np.abs(r0.potential) + abs(k) * np.abs(q).sum() + 1.0)
    assert np.all(np.abs(r1.potential - want) <= tol)
    np.testing.assert_array_equal(r1.gradient, r0.gradient / s)
    d0, g0 = fb.direct(p, q, targets=targets)
    d1, g1 = fb.direct(p * s, q, targets=ts)
    assert np.all(np.abs(d1 - (d0 + k * math.log(2.0) * interacting)) <= tol)
    np.testing.assert_allclose(g1 * s, g0, rtol=1e-13, atol=1e-300)


# ---- regressions from the hostile-input review -------------------------------------------------


@pytest.fixture(scope="module")
def unit():
    return np.random.default_rng(12).uniform(-1, 1, (300, 2))


@pytest.mark.parametrize("k", [532, 1000, -1000, -600])
def test_fmn_at_extreme_scales(unit, k):
    g = fb.fmn(unit)
    h = fb.fmn(unit * 2.0**k)
    np.testing.assert_array_equal(g.edges, h.edges)
    np.testing.assert_array_equal(g.kinds, h.kinds)


def test_fmn_two_points_far_apart():
    assert fb.fmn([[0, 0], [2e150, 0]], leaf_size=1).edges.tolist() == [[0, 1]]
    assert fb.fmn([[-1.7e308, 0], [1.7e308, 1e308]], leaf_size=1).edges.tolist() == [[0, 1]]


def test_fmn_kernels_never_leave_missing_indices():
    # The kernels alone (no frame): squared distances overflow to inf, yet a pair is chosen.
    fb.fmn(np.zeros((2, 2)))  # initialise Taichi
    from fmnbench.kernels import fmn as K

    pts = np.array([[-1e300, 0.0], [1e300, 0.0], [1e300, 1e300]])
    order = np.arange(3, dtype=np.int64)
    out = np.full((1, 2), -7, np.int64)
    K.closest_pairs(np.array([[0, 1]], np.int32), np.array([0, 1], np.int32),
                    np.array([1, 3], np.int32), pts, order, out)
    assert out.tolist() == [[0, 1]]
    near = np.full(1, -7, np.int64)
    K.nearest_vertex(np.array([0], np.int32), pts, order, np.zeros((1, 2)), np.array([4e300]),
                     np.array([0], np.int32), np.array([3], np.int32), np.array([1], np.int32),
                     np.array([1], np.int32), near)
    assert near.tolist() == [1]


@pytest.mark.parametrize("scale", [3e150, 9e-302, 1.7e308 / 2, 4e-308 * 2**30])
def test_baselines_at_extreme_scales(unit, scale):
    x = unit * scale
    d, g = fb.delaunay(unit), fb.gabriel(unit)
    assert d.n_edges > 600  # not the collinear fallback (a path: 299 edges)
    np.testing.assert_array_equal(fb.delaunay(x).edges, d.edges)
    np.testing.assert_array_equal(fb.gabriel(x).edges, g.edges)
    ct = fb.connectivity_threshold(unit)
    np.testing.assert_allclose(fb.connectivity_threshold(x) / scale, ct, rtol=1e-14)
    np.testing.assert_array_equal(emst_edges(x), emst_edges(unit))


@pytest.mark.parametrize("scale", [1e160, 1e-300, 1e300])  # (at 1e308 gradients are subnormal)
def test_fmm_at_extreme_scales(unit, scale):
    q = np.random.default_rng(3).normal(size=len(unit))
    r0 = fb.fmm(unit, q, eps=0.5e-9)
    r = fb.fmm(unit * scale, q, eps=0.5e-9)
    want = r0.potential + math.log(scale) * (q.sum() - q)
    assert np.isfinite(r.potential).all() and np.isfinite(r.gradient).all()
    np.testing.assert_allclose(r.potential, want, rtol=1e-12, atol=1e-12 * np.abs(want).max())
    np.testing.assert_allclose(r.gradient * scale, r0.gradient, rtol=1e-12,
                               atol=1e-12 * np.abs(r0.gradient).max())
    pd, gd = fb.direct(unit * scale, q)
    np.testing.assert_allclose(r.gradient, gd, rtol=0, atol=1e-8 * np.abs(gd).max())


def test_ordinary_inputs_get_the_identity_frame(unit):
    assert frame_of(unit).is_identity
    assert frame_of(unit * 1e150).is_identity  # inside the window: computed as given
    tree = fb.quadtree(unit)
    assert tree.work_vertices is tree.vertices
    np.testing.assert_array_equal(tree.center, tree.work_center)


def test_mixed_scales_triangulated_exactly():
    # Qhull refuses the mix; the exact triangulation (tests/test_exact_delaunay.py) takes over
    rng = np.random.default_rng(1)
    pts = np.concatenate([rng.normal(0, 1e-9, (100, 2)), [[1e9, 0]]])
    with warnings.catch_warnings():
        warnings.simplefilter("error", PrecisionWarning)
        d = fb.delaunay(pts)
    assert d.n_edges > 2 * len(pts) and fb.crossings(d) == 0
    g = fb.fmn(pts)  # the FMN itself is fine at any mix of scales
    assert nx_connected(g)


def nx_connected(g):
    from scipy.sparse.csgraph import connected_components

    return connected_components(g.to_scipy(), directed=False)[0] == 1


def test_tight_cluster_far_from_origin():
    # a cluster of spread ~2e-12 at 0.5, on a grid so that the translation is exact
    a = np.random.default_rng(2).integers(0, 2**12, (300, 2))
    pts = 0.5 + a * 2.0**-51
    t = time.perf_counter()
    d = fb.delaunay(pts)
    assert time.perf_counter() - t < 0.5
    np.testing.assert_array_equal(d.edges, fb.delaunay(a.astype(float)).edges)
    np.testing.assert_array_equal(fb.fmn(pts).edges, fb.fmn(a.astype(float)).edges)
    q = np.random.default_rng(4).normal(size=len(pts))
    res, (pd, gd) = fb.fmm(pts, q, eps=0.5e-9), fb.direct(pts, q)
    np.testing.assert_allclose(res.gradient, gd, atol=1e-8 * np.abs(gd).max())
    np.testing.assert_allclose(res.potential, pd, atol=1e-8 * np.abs(pd).max())


def test_unresolvable_spread_warns():
    pts = 1e9 + np.random.default_rng(0).uniform(0, 1e-6, (50, 2))
    with pytest.warns(PrecisionWarning, match="resolves only about"):
        fb.fmn(pts)
    with warnings.catch_warnings():
        warnings.simplefilter("error", PrecisionWarning)
        fb.fmn(0.5 + np.random.default_rng(0).uniform(0, 1e-9, (50, 2)))  # resolvable


def test_leaf_size_beyond_int32(unit):
    assert validate.check_leaf_size(2**40) == 2**31 - 1
    assert fb.fmn(unit, leaf_size=2**40).n_edges == 300 * 299 // 2
    assert fb.quadtree(unit, leaf_size=2**40).n_boxes == 1
    q = np.ones(len(unit))
    pd = fb.direct(unit, q)[0]
    np.testing.assert_allclose(fb.fmm(unit, q, leaf_size=2**40).potential, pd, rtol=1e-13,
                               atol=1e-13 * np.abs(pd).max())


@pytest.mark.parametrize("eps", [1e-300, 1e-16, 4.9e-16])
def test_eps_below_float64_refused(eps):
    for call in (lambda: fb.fmm(np.eye(2), [1.0, 1.0], eps=eps),
                 lambda: fb.fmn(np.eye(2), eps=eps), lambda: fb.quadtree(np.eye(2), eps=eps)):
        with pytest.raises(ValueError, match=r"eps must be in \[5e-16, 1\)"):
            call()


def test_eps_lower_bound_is_accepted():
    assert fb.leaf_size_for_eps(validate.EPS_MIN) == 45
    from fmnbench.multipole.driver import nterms

    assert nterms(validate.EPS_MIN) < 60


# ---- API errors: ValueError naming the argument ------------------------------------------------


def test_wrong_types_are_value_errors(unit):
    with pytest.raises(ValueError, match="tree must be a fmnbench.QuadTree"):
        fb.fmn(unit, tree="x")
    with pytest.raises(ValueError, match="tree must be a fmnbench.QuadTree"):
        fb.fmm(unit, np.ones(len(unit)), tree="x")
    with pytest.raises(ValueError, match="graph must be a fmnbench.Graph"):
        fb.restrict("x", 0.1)


def test_graph_from_edges_refuses_bad_input():
    pts = np.zeros((4, 2))
    with pytest.raises(ValueError, match="NaN or infinite"):
        fb.Graph.from_edges([[0, 0], [np.nan, 1]], [[0, 1]])
    with pytest.raises(ValueError, match="NaN or infinite"):
        fb.Graph.from_edges([[0, 0], [np.inf, 1]], [[0, 1]])
    for bad in ([[0, 1.5]], [[0, np.nan]], [[True, False]], [["a", "b"]], [[0, 1, 2]]):
        with pytest.raises(ValueError, match="edges"):
            fb.Graph.from_edges(pts, bad)
    assert fb.Graph.from_edges(pts, [[3.0, 1.0]]).edges.tolist() == [[1, 3]]
    with pytest.raises(ValueError, match="kinds"):
        fb.Graph.from_edges(pts, [[0, 1], [1, 2]], kinds=[0])


@pytest.mark.parametrize("charges", [np.ones(3) + 1j, [1, 2j, 3], np.ones(3, complex)])
def test_complex_charges_refused(charges):
    x = np.arange(6.0).reshape(3, 2)
    with pytest.raises(ValueError, match="complex"):
        fb.fmm(x, charges)
    with pytest.raises(ValueError, match="complex"):
        fb.direct(x, charges)


@pytest.mark.parametrize("name,content,match", [
    ("empty.csv", b"", "no points in"),
    ("header.csv", b"x,y\n", "no points in"),
    ("comments.txt", b"# nothing\n\n", "no points in"),
    ("binary.csv", bytes(range(256)), "not a text or .npy file"),
    ("latin.csv", b"\xff\xfe1,2\n", "not a text or .npy file"),
    ("fake.npy", b"1,2\n3,4\n", "not a valid .npy file"),
    ("one_column.csv", b"1,2\n3\n", "two columns"),
])
def test_load_points_refuses_bad_files(tmp_path, name, content, match):
    from fmnbench.core.io import load_points

    f = tmp_path / name
    f.write_bytes(content)
    with pytest.raises(ValueError, match=match) as info:
        load_points(f)
    assert "\n" not in str(info.value)


def test_load_points_npy_cases(tmp_path):
    from fmnbench.core.io import load_points

    np.save(tmp_path / "obj.npy", np.array([{"a": 1}], dtype=object), allow_pickle=True)
    np.save(tmp_path / "empty.npy", np.zeros((0, 2)))
    np.save(tmp_path / "ok.npy", np.ones((3, 2)))
    for f, match in (("obj.npy", "Python objects"), ("empty.npy", "no points in")):
        with pytest.raises(ValueError, match=match) as info:
            load_points(tmp_path / f)
        assert "unsafely" not in str(info.value) and "\n" not in str(info.value)
    assert load_points(tmp_path / "ok.npy").shape == (3, 2)
    with pytest.raises(ValueError, match="not a file"):
        load_points(tmp_path)


# ---- subprocesses: inputs that once ended in a signal ------------------------------------------

_PRELUDE = ("import numpy as np, fmnbench as fb\n"
            "U = np.random.default_rng(0).uniform(-1, 1, (300, 2))\n")

#: name -> (statement, expected outcome: "ok" or the ValueError text)
SIGNAL_PRONE = {
    "fmn_2pow532": ("fb.fmn(U * 2.0**532)", "ok"),
    "fmn_2e150_leaf1": ("fb.fmn([[0, 0], [2e150, 0]], leaf_size=1)", "ok"),
    "fmn_2pow-1000": ("fb.fmn(U * 2.0**-1000)", "ok"),
    "fmn_max_float": ("fb.fmn(np.array([[-1.79e308, -1.79e308], [1.79e308, 1.79e308], "
                      "[0, 0]]), leaf_size=1)", "ok"),
    "fmn_leaf_2pow40": ("assert fb.fmn(U, leaf_size=2**40).n_edges == 44850", "ok"),
    "fmm_1e300": ("assert np.isfinite(fb.fmm(U * 1e300, np.ones(300)).potential).all()", "ok"),
    "fmm_eps_1e-300": ("fb.fmm(U, np.ones(300), eps=1e-300)", "eps must be in"),
    "fmm_tree_str": ("fb.fmn(U, tree='x')", "tree must be a"),
    "restrict_str": ("fb.restrict('x', 0.1)", "graph must be a"),
}


@pytest.fixture(scope="module")
def signal_runs():
    """Run every SIGNAL_PRONE statement in its own interpreter, all at once (in parallel)."""
    root = str(Path(__file__).resolve().parents[1])
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [root, *filter(None, [os.environ.get("PYTHONPATH")])]), FMNBENCH_THREADS="1")
    procs = {name: subprocess.Popen([sys.executable, "-c", _PRELUDE + stmt + "\nprint('OK')"],
                                    stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                    env=env)
             for name, (stmt, _) in SIGNAL_PRONE.items()}
    out = {}
    for name, proc in procs.items():
        try:
            stdout, stderr = proc.communicate(timeout=240)
        except subprocess.TimeoutExpired:
            proc.kill()
            stdout, stderr = proc.communicate()
        out[name] = (proc.returncode, stdout, stderr)
    return out


@pytest.mark.parametrize("name", list(SIGNAL_PRONE))
def test_hostile_input_never_kills_the_process(signal_runs, name):
    rc, stdout, stderr = signal_runs[name]
    assert rc >= 0, f"{name}: killed by signal {-rc}\n{stderr[-2000:]}"
    expected = SIGNAL_PRONE[name][1]
    if expected == "ok":
        assert rc == 0 and "OK" in stdout, stderr[-2000:]
    else:
        assert rc == 1, stderr[-2000:]
        last = stderr.strip().splitlines()[-1]
        assert last.startswith("ValueError:") and expected in last, last
