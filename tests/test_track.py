"""fmnbench track: trajectory readers, links followed by agent id, the stable FMN on recorded
motion, and agreement with a motion run's own FMNs."""

import csv
import json

import numpy as np
import pytest
from click.testing import CliRunner

import fmnbench as fb
from fmnbench.cli.main import cli
from fmnbench.core.graph import Kind
from fmnbench.motion.linkstats import LinkTracker
from fmnbench.motion.track_report import AnimationFrames, track_and_save
from fmnbench.motion.track_run import KEY_BASE, run_track
from fmnbench.motion.trajectories import Frame, open_trajectories


def _synthetic(frames=6, agents=12, seed=0):
    """frames x agents x 2 with NaN where an agent is absent (some enter, some leave)."""
    rng = np.random.default_rng(seed)
    x = rng.uniform(-1, 1, (agents, 2))
    pos = np.empty((frames, agents, 2))
    for f in range(frames):
        x = x + rng.normal(0, 0.05, x.shape)
        pos[f] = x
    pos[:2, 0] = np.nan  # agent 0 enters at frame 2
    pos[4:, 1] = np.nan  # agent 1 leaves at frame 4
    return pos


def _rows(pos):
    for f in range(pos.shape[0]):
        for a in range(pos.shape[1]):
            if not np.isnan(pos[f, a]).any():
                yield a, f, float(pos[f, a, 0]), float(pos[f, a, 1])


def _frames_of(pos):
    out = []
    for f in range(pos.shape[0]):
        ids = np.flatnonzero(~np.isnan(pos[f]).any(axis=1))
        out.append((f, ids.tolist(), pos[f, ids]))
    return out


def _write(tmp_path, pos, kind):
    if kind == "npy":
        p = tmp_path / "t.npy"
        np.save(p, pos)
        return p, {}
    if kind == "npz":
        p = tmp_path / "t.npz"
        np.savez(p, positions=pos, other=np.zeros(3))
        return p, {}
    if kind == "npz-compressed":  # one unnamed array, deflated (read as a stream)
        p = tmp_path / "t.npz"
        np.savez_compressed(p, pos)
        return p, {}
    if kind == "text":  # PeTrack-like: grouped by agent (not by frame), comments, 5th column
        p = tmp_path / "t.txt"
        rows = sorted(_rows(pos))
        p.write_text("# id frame x y z\n" + "".join(f"{a} {f} {x!r} {y!r} 1.7\n"
                                                    for a, f, x, y in rows))
        return p, {}
    if kind == "columns":
        p = tmp_path / "t.dat"
        p.write_text("".join(f"{f}, {a}, {x!r}, {y!r}\n" for a, f, x, y in _rows(pos)))
        return p, {"columns": "frame,id,x,y"}
    p = tmp_path / "t.csv"  # a header in another order, an extra column
    p.write_text("Frame,X,extra,ID,Y\n" + "".join(f"{f},{x!r},0,{a},{y!r}\n"
                                                  for a, f, x, y in _rows(pos)))
    return p, {}


@pytest.mark.parametrize("kind", ["npy", "npz", "npz-compressed", "text", "columns", "csv"])
def test_each_format_round_trips(tmp_path, kind):
    pos = _synthetic()
    path, kw = _write(tmp_path, pos, kind)
    traj = open_trajectories(path, **kw)
    got = [(fr.frame, fr.ids.tolist(), fr.xy) for fr in traj]
    want = _frames_of(pos)
    assert [g[:2] for g in got] == [w[:2] for w in want]
    for g, w in zip(got, want):
        assert np.array_equal(g[2], w[2])  # exact: repr floats round-trip
    if kind == "text":
        assert traj.notes["rows not sorted by frame, sorted"] == sum(1 for _ in _rows(pos))


def test_subsampling_and_scale(tmp_path):
    pos = _synthetic(frames=10)
    path, _ = _write(tmp_path, pos, "csv")
    traj = open_trajectories(path, every=3, frames="2:9", scale=2.0)
    got = list(traj)
    assert [fr.frame for fr in got] == [2, 5, 8]
    assert np.array_equal(got[0].xy, 2.0 * pos[2][~np.isnan(pos[2]).any(axis=1)])


def test_chunked_text_matches(tmp_path, monkeypatch):
    import fmnbench.motion.trajectories as T

    pos = _synthetic(frames=8, agents=30)
    path, _ = _write(tmp_path, pos, "columns")
    whole = [(f.frame, f.ids.tolist(), f.xy.tolist()) for f in
             open_trajectories(path, columns="frame,id,x,y")]
    monkeypatch.setattr(T, "CHUNK_ROWS", 7)
    chunked = [(f.frame, f.ids.tolist(), f.xy.tolist()) for f in
               open_trajectories(path, columns="frame,id,x,y")]
    assert chunked == whole


@pytest.mark.parametrize("content, match", [
    ("", "no trajectory rows"),
    ("# only a comment\n\n", "no trajectory rows"),
    ("1 0 0.0 0.0\n2 0 1.0 a\n", "line 2: y 'a' is not a number"),
    ("1 0 0.0 0.0\n2 0 1.0\n", "line 2: expected at least 4 fields"),
    ("1 0 0 0\n2 0 1 1\n1 0 2 2\n", "line 3: agent 1 appears twice in frame 0 \\(also on line 1"),
    ("1.5 0 0 0\n2 0 1 1\n", "line 1: id '1.5' is not an integer"),
    ("1 0 inf 0\n2 0 1 1\n", "line 1: an infinite coordinate"),
    ("agent,t,x,y\n1,0,0,0\n", "does not name the column\\(s\\) id, frame"),
])
def test_bad_text_input(tmp_path, content, match):
    p = tmp_path / "bad.txt"
    p.write_text(content)
    with pytest.raises(ValueError, match=match) as info:
        list(open_trajectories(p))
    assert "\n" not in str(info.value)


def test_documented_handling_is_counted(tmp_path):
    p = tmp_path / "t.txt"
    # frame 0: a NaN row; frame 1: one agent (skipped); frames out of order
    p.write_text("1 2 0 0\n2 2 1 1\n1 0 0 0\n2 0 nan 1\n3 0 1 0\n1 1 0 0\n")
    traj = open_trajectories(p)
    got = [(fr.frame, fr.ids.tolist()) for fr in traj]
    assert got == [(0, [1, 3]), (2, [1, 2])]
    assert dict(traj.notes) == {"rows not sorted by frame, sorted": 6,
                                "rows with a NaN coordinate, agent taken as absent": 1,
                                "frames with fewer than 2 agents, skipped": 1}


def test_csv_needs_header(tmp_path):
    p = tmp_path / "t.csv"
    p.write_text("1,0,0,0\n")
    with pytest.raises(ValueError, match="header naming id, frame, x, y"):
        open_trajectories(p)
    assert len(list(open_trajectories(p, columns="id,frame,x,y"))) == 0  # one agent: skipped


def _hand_frames():
    """Agents 1, 2, 3 near the origin and 4 far; then 4 leaves, 3 jumps away and 5 takes its
    old place; then 2 leaves."""
    f0 = Frame(0, np.array([1, 2, 3, 4]), np.array([[0, 0], [1, 0], [0, 1], [5, 5.0]]))
    f1 = Frame(1, np.array([1, 2, 3, 5]), np.array([[0, 0], [1, 0], [3, 3], [0, 1.0]]))
    f2 = Frame(2, np.array([1, 3, 5]), np.array([[0, 0], [3, 3], [0, 1.0]]))
    return [f0, f1, f2]


def test_enter_leave_survival_by_agent_id():
    res = run_track(_hand_frames(), ("rgg",), range_r=1.2)
    rows = res["rows"]
    # frame 0: 1-2, 1-3. frame 1: 1-2, 1-5; shared agents {1, 2, 3}: old 1-2, 1-3, new 1-2
    assert rows[0]["edges"] == 2 and rows[1]["edges"] == 2
    assert rows[1]["kept"] == 1 and rows[1]["survival"] == 0.5 and rows[1]["jaccard"] == 0.5
    # frame 2: 1-5 only; shared {1, 3, 5}: old 1-5, new 1-5
    assert rows[2]["kept"] == 1 and rows[2]["survival"] == 1.0 and rows[2]["jaccard"] == 1.0
    assert res["agents_seen"] == 5
    d, obs = res["lifetimes"]["rgg"]["durations"], res["lifetimes"]["rgg"]["observed"]
    # 1-3 died after 1 frame (both agents present); 1-2 censored at 2 (agent 2 left);
    # 1-5 running for 2
    assert sorted(zip(d.tolist(), obs.tolist())) == [(1, True), (2, False), (2, False)]


def test_link_tracker_censoring():
    t = LinkTracker()
    t.update(np.array([1, 2, 3]))
    t.update(np.array([3]), censored=np.array([2]))
    d, obs = t.lifetimes()
    assert sorted(zip(d.tolist(), obs.tolist())) == [(1, False), (1, True), (2, False)]


def test_stable_fmn_follows_agents_and_matches_direct_calls():
    pos = _synthetic(frames=5, agents=80, seed=3)
    pos[:, :2] = pos[3, :2]  # no NaN: the same agents in every frame
    frames = [Frame(f, np.arange(80), pos[f]) for f in range(5)]
    res = run_track(frames, ("fmn(h=0.25)",))
    prev = None
    for f, row in enumerate(res["rows"]):
        g = fb.fmn(pos[f]) if prev is None else fb.fmn(pos[f], previous=prev, hysteresis=0.25)
        assert row["edges"] == g.n_edges
        prev = g
    # with agents entering and leaving it still gives a connected FMN every frame
    frames = list(open_trajectories_array(_synthetic(frames=6, agents=80, seed=4)))
    res = run_track(frames, ("fmn(h=0.25)", "fmn"))
    assert all(r["components"] == 1 for r in res["rows"])
    assert all(0 <= r["survival"] <= 1 for r in res["rows"][2:])


def open_trajectories_array(pos):
    for f in range(pos.shape[0]):
        ids = np.flatnonzero(~np.isnan(pos[f]).any(axis=1))
        yield Frame(f, ids, pos[f, ids])


def test_track_on_motion_trajectories_agrees_with_the_run(tmp_path):
    """The motion run's own FMN survival, exactly, from its float64 trajectories.npz."""
    from fmnbench.motion.recording import read_records_csv
    from fmnbench.motion.report import run_and_save
    from fmnbench.motion.simulation import load_motion_config

    cfg = load_motion_config(None, robots=150, steps=6, record_every=1, seed=2)
    cfg.update(trajectory_dtype="float64", animation_frames=0)
    run_and_save(cfg, tmp_path / "m")
    rec = read_records_csv(tmp_path / "m" / "metrics.csv")
    summary = track_and_save(tmp_path / "m" / "trajectories.npz", tmp_path / "t",
                             families=("fmn",), animation_frames=0)
    with open(tmp_path / "t" / "frames.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert [float(r["survival"]) for r in rows[1:]] == rec["edge_survival"][1:].tolist()
    assert [int(r["edges"]) for r in rows] == rec["n_edges"].astype(int).tolist()
    assert summary["frames"] == 7 and summary["agents_seen"] == 150


def test_cli_track_outputs_and_errors(tmp_path):
    pos = _synthetic(frames=5, agents=40)
    path, _ = _write(tmp_path, pos, "csv")
    out = tmp_path / "out"
    res = CliRunner().invoke(cli, ["track", str(path), "--families", "fmn,gabriel,rgg",
                                   "--range", "0.5", "--stable", "0.25", "--out", str(out),
                                   "--animation-frames", "3"])
    assert res.exit_code == 0, res.output
    assert res.output.index("writing figures and GIF (track, track.gif; --no-plots skips "
                            "them) ...") < res.output.index("track: 5 frames")
    s = json.loads((out / "summary.json").read_text())
    assert s["families"] == ["fmn", "gabriel", "rgg", "fmn(h=0.25)"]
    for f in s["families"]:
        assert set(s["per_family"][f]) == {"survival_mean", "jaccard_mean",
                                           "median_lifetime_frames", "range_violation_mean",
                                           "edges_mean", "eff_per_edge_mean", "build_s_median"}
    assert s["per_family"]["rgg"]["range_violation_mean"] == 0.0
    for f in ("frames.csv", "track.png", "track.pdf", "track.gif", "provenance.json"):
        assert (out / f).exists(), f
    with open(out / "frames.csv") as fh:
        assert len(list(csv.DictReader(fh))) == 5 * 4
    for args, match in ((["--stable", "1e9"], "--stable must be a number from 0 to 1"),
                        (["--families", "rgg"], "needs --range"),
                        (["--families", "knn"], "unknown family 'knn'"),
                        (["--every", "0"], "--every must be an integer >= 1"),
                        (["--frames", "5:2"], "B > A")):
        res = CliRunner().invoke(cli, ["track", str(path), "--out", str(tmp_path / "x"),
                                       "--no-plots", *args])
        assert res.exit_code == 2 and match in res.output, res.output
        assert "Traceback" not in res.output
    bad = tmp_path / "dup.txt"
    bad.write_text("1 0 0 0\n1 0 1 1\n")
    res = CliRunner().invoke(cli, ["track", str(bad), "--out", str(tmp_path / "y")])
    assert res.exit_code == 2 and "Error:" in res.output and "line 2" in res.output


def test_animation_frames_bounded_and_even():
    a = AnimationFrames(8)
    fr = Frame(0, np.arange(3), np.zeros((3, 2)))
    for k in range(100):
        a.offer(k, Frame(k, fr.ids, fr.xy), np.zeros((0, 2)))
        assert len(a.kept) < 8
    idx = [f[0] for f in a.kept]
    assert idx[0] == 0 and len(set(np.diff(idx))) == 1 and idx[-1] >= 100 - 2 * np.diff(idx)[0]


def test_link_keys_unique_by_agent():
    from fmnbench.motion.track_run import link_keys

    keys = link_keys(np.array([[0, 1], [1, 2]]), np.array([7, 3, 5]))
    assert keys.tolist() == sorted([3 * KEY_BASE + 7, 3 * KEY_BASE + 5])


# ---- item 3: one reader: a header naming x and y is obeyed ---------------------------------


def test_point_header_obeyed(tmp_path):
    from fmnbench.core.io import load_points

    p = tmp_path / "p.csv"
    p.write_text("id,x,y\n7,0.5,1.5\n8,2.5,3.5\n")
    assert load_points(p).tolist() == [[0.5, 1.5], [2.5, 3.5]]
    p.write_text("Y,X\n1,2\n3,4\n")
    assert load_points(p).tolist() == [[2, 1], [4, 3]]
    p.write_text("lon,lat\n1,2\n3,4\n")  # two unnamed columns: x, y
    assert load_points(p).tolist() == [[1, 2], [3, 4]]
    p.write_text("id,a,b\n1,2,3\n")
    with pytest.raises(ValueError, match="does not name the column\\(s\\) x, y"):
        load_points(p)
    p.write_text("id,x,y\n1,2,3\n")
    res = CliRunner().invoke(cli, ["graph", str(p), "--family", "delaunay", "--out",
                                   str(tmp_path / "g")])
    assert res.exit_code == 0, res.output


# ---- item 4: the stable FMN's options are bounded -------------------------------------------


def test_stable_options_bounded(tmp_path):
    p = np.random.default_rng(0).uniform(-1, 1, (40, 2))
    g = fb.fmn(p)
    for h in (1.5, 1e9, -0.1, float("nan"), "a"):
        with pytest.raises(ValueError, match="hysteresis must be a number from 0 to 1"):
            fb.fmn(p, previous=g, hysteresis=h)
    assert fb.fmn(p, previous=g, hysteresis=1.0).n_edges > 0
    with pytest.raises(ValueError, match="split_hysteresis must be an integer from 0 to 64"):
        fb.fmn(p, previous=g, hysteresis=0.25, split_hysteresis=65)
    res = CliRunner().invoke(cli, ["motion", "--stable", "1e9", "--robots", "10", "--steps",
                                   "1", "--out", str(tmp_path / "m")])
    assert res.exit_code == 2 and "hysteresis" in res.output and "from 0 to 1" in res.output
    assert not (tmp_path / "m").exists() or not any((tmp_path / "m").iterdir())


@pytest.mark.parametrize("cliques", ["follow", "grid"])
def test_stable_fmn_with_agents_entering_leaving_against_oracle(monkeypatch, cliques):
    """The stable FMN given the previous frame's graph mapped by agent id obeys the stable
    rules (the plain-Python oracles of test_stable_follow and test_stable_fmn) with new
    agents free (in their own leaf)."""
    import tests.test_stable_fmn as oracle
    import tests.test_stable_follow as follow
    from fmnbench.motion.track_run import map_previous
    from fmnbench.tree.stable import stable_quadtree

    box_of_key = oracle._box_of_key
    monkeypatch.setattr(oracle, "_box_of_key",
                        lambda key: (0, -(2**40), 0) if key < 0 else box_of_key(key))
    rng = np.random.default_rng(5)
    ids0 = np.arange(0, 120)
    x0 = rng.uniform(-1, 1, (120, 2))
    prev = fb.fmn(x0)
    for step in range(3):
        # ten agents leave, ten enter, the rest move
        ids1 = np.sort(np.concatenate([ids0[10:], np.arange(10) + 1000 * (step + 1)]))
        pos = {int(i): p for i, p in zip(ids0, x0)}
        x1 = np.array([pos[int(i)] + rng.normal(0, 0.02, 2) if int(i) in pos
                       else rng.uniform(-1, 1, 2) for i in ids1])
        g0, same = map_previous(prev, ids0, ids1, x1)
        assert not same and g0.n_nodes == len(ids1)
        tree = stable_quadtree(x1, g0.meta["tree"], 2, incremental=False)
        new = np.isin(ids1, ids0, invert=True)
        leaf = tree.leaf_of_vertex()
        if cliques == "follow":
            g = fb.fmn(x1, tree=tree, previous=g0, hysteresis=0.25)
            follow._check(g, g0, 0.25)
            # an entering agent is free: it joins the fresh clique of its leaf
            of = g.meta["clique_of"]
            fresh = of >= g.meta["n_carried_cliques"]
            assert fresh[new].all()
            assert all(len(set(leaf[of == c])) == 1 for c in np.unique(of[fresh]))
        else:
            g = fb.fmn(x1, tree=tree, previous=g0, hysteresis=0.25, cliques="grid")
            member, want = oracle._oracle_stable(g, g0, 0.25)
            got = {tuple(e): Kind(c) for e, c in zip(g.edges.tolist(), g.kinds)
                   if c != Kind.BRIDGE}
            assert got == want
            assert (np.asarray(member)[new] == leaf[new]).all()
        prev, ids0, x0 = g, ids1, x1


def test_shipped_pedestrian_file_and_motion_kinds():
    from pathlib import Path

    from fmnbench.motion import kinds

    traj = open_trajectories(Path(__file__).parent / "data" / "pedestrians.txt")
    frames = list(traj)
    assert len(frames) == 150 and not traj.notes
    sets = [set(f.ids.tolist()) for f in frames]
    assert any(a - b for a, b in zip(sets, sets[1:])) and any(b - a for a, b in
                                                              zip(sets, sets[1:]))
    for kind in kinds.KINDS:
        a = [f.xy for f in kinds.frames(kind, 60, 3, seed=1)]
        b = [f.xy for f in kinds.frames(kind, 60, 3, seed=1)]
        assert len(a) == 4 and all(np.array_equal(p, q) for p, q in zip(a, b))


def test_fig7_kinds_paired_intervals():
    from fmnbench.experiments.fig7_kinds import kind_run, paired_kinds

    per_kind = {k: [kind_run(k, 60, 4, seed, 0.25) for seed in (1, 2)]
                for k in ("crossing", "rotation")}
    out = paired_kinds(per_kind, 0.25, seed=3)
    for k, v in out.items():
        assert v["runs"] == 2 and v["agents_mean"] == 60
        assert [p["comparison"].split(":")[0] for p in v["paired"]] == [k] * 3
        diffs = [r["survival_fmn(h=0.25)"] - r["survival_fmn"] for r in per_kind[k]]
        assert v["paired"][0]["mean"] == pytest.approx(np.mean(diffs))
        lo, hi = v["paired"][0]["ci95"]
        assert min(diffs) - 1e-12 <= lo <= hi <= max(diffs) + 1e-12
        assert all(0 < v["survival_mean"][f] <= 1 for f in v["survival_mean"])
    assert paired_kinds(per_kind, 0.25, seed=3) == out  # seeded


def test_npy_frames_streamed_fortran_and_truncated(tmp_path):
    """.npy frames are read one by one (no memory map), in C or Fortran order; a truncated
    file is refused at once, naming the sizes."""
    pos = _synthetic(frames=4, agents=7)
    np.save(tmp_path / "c.npy", pos)
    np.save(tmp_path / "f.npy", np.asfortranarray(pos))
    got = {}
    for name in ("c", "f"):
        frames = list(open_trajectories(tmp_path / f"{name}.npy"))
        got[name] = frames
        for fr in frames:
            np.testing.assert_array_equal(fr.xy, pos[fr.frame, fr.ids])
    assert [fr.frame for fr in got["c"]] == [fr.frame for fr in got["f"]] == [0, 1, 2, 3]
    raw = (tmp_path / "c.npy").read_bytes()
    (tmp_path / "cut.npy").write_bytes(raw[:-16])
    with pytest.raises(ValueError, match="the array is truncated"):
        open_trajectories(tmp_path / "cut.npy")
    (tmp_path / "fake.npy").write_bytes(b"1 2 3\n")
    with pytest.raises(ValueError, match="not a valid .npy file"):
        open_trajectories(tmp_path / "fake.npy")
    np.save(tmp_path / "obj.npy", np.array([[[{"a": 1}, 2]]], dtype=object), allow_pickle=True)
    with pytest.raises(ValueError, match="Python objects"):
        open_trajectories(tmp_path / "obj.npy")
