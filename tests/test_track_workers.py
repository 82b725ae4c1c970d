"""fmnbench track on several cores: the plain families' frames measured in worker processes
give the serial run's rows and lifetimes, chunk borders included."""

import csv
import functools
import json

import numpy as np
import pytest
from click.testing import CliRunner

from fmnbench.cli.main import cli
from fmnbench.motion import track_workers
from fmnbench.motion.track_frames import BuildSpec, measure_frames
from fmnbench.motion.track_run import run_track
from fmnbench.motion.trajectories import Frame

TIMING = ("build_s",)


def _frames(n_frames=7, agents=60, seed=5):
    """Drifting agents; one leaves at frame 3 and comes back at 5, one enters at 2."""
    rng = np.random.default_rng(seed)
    x = rng.uniform(-1, 1, (agents, 2))
    out = []
    for f in range(n_frames):
        x = x + rng.normal(0, 0.03, x.shape)
        ids = np.arange(agents)
        keep = np.ones(agents, bool)
        if 3 <= f < 5:
            keep[7] = False
        if f < 2:
            keep[11] = False
        out.append(Frame(f, ids[keep], x[keep].copy()))
    return out


def _strip(rows):
    return [{k: v for k, v in r.items() if k not in TIMING} for r in rows]


def _same(a, b):
    """Rows equal field by field (NaN equal to NaN)."""
    assert len(a) == len(b)
    for ra, rb in zip(_strip(a), _strip(b)):
        assert ra.keys() == rb.keys()
        for k in ra:
            va, vb = ra[k], rb[k]
            if isinstance(va, float) and np.isnan(va):
                assert isinstance(vb, float) and np.isnan(vb), (k, ra, rb)
            else:
                assert va == vb, (k, ra, rb)


def _lifetimes_equal(la, lb):
    for f in la:
        for q in ("durations", "observed", "km_t", "km_s"):
            np.testing.assert_array_equal(la[f][q], lb[f][q])


def test_workers_give_the_serial_rows_and_lifetimes_across_chunk_borders(monkeypatch):
    frames = _frames()
    fams = ("fmn", "gabriel", "rgg", "fmn(h=0.25)")
    serial = run_track(frames, fams, range_r=0.5)
    assert serial["rows"]
    # chunks of 2 frames: borders between frames 1|2, 3|4, 5|6, where agents enter and leave;
    # here=False sends every chunk to the worker, so none is measured in this process
    source = track_workers.measured_frames(frames, ("fmn", "gabriel", "rgg"),
                                           BuildSpec(range_r=0.5), 2, chunk_frames=2,
                                           here=False)
    seen = []
    for fr, done in source:
        assert all(m.graph is None for m in done.values())  # measured by the worker
        seen.append(fr.frame)
    assert seen == list(range(7))
    # run_track with every plain family's chunk measured by the worker (the stable FMN here)
    monkeypatch.setattr(track_workers, "measured_frames",
                        functools.partial(track_workers.measured_frames, here=False))
    edges = {}
    parallel = run_track(frames, fams, range_r=0.5, workers=2, chunk_frames=2,
                         on_frame=lambda k, fr, g: edges.setdefault(k, {
                             f: np.array(g[f].edges) for f in g}))
    want = {}
    run_track(frames, fams, range_r=0.5, on_frame=lambda k, fr, g: want.setdefault(k, {
        f: np.array(g[f].edges) for f in g}))
    assert edges.keys() == want.keys()
    for k in want:  # the graphs handed to on_frame, made from a worker's edges
        assert list(edges[k]) == list(fams)
        for f in fams:
            np.testing.assert_array_equal(edges[k][f], want[k][f])
    _same(serial["rows"], parallel["rows"])
    _lifetimes_equal(serial["lifetimes"], parallel["lifetimes"])
    # every transition counted once: one survival per family per frame after the first
    surv = [r for r in parallel["rows"] if r["family"] == "fmn" and np.isfinite(r["survival"])]
    assert len(surv) == 6


def test_worker_measures_equal_this_process_measures_bit_for_bit():
    frames = _frames(n_frames=4, agents=90, seed=8)
    spec = BuildSpec()
    here = measure_frames(("fmn", "delaunay"), spec, [fr.xy for fr in frames])
    got = [d for _, d in track_workers.measured_frames(frames, ("fmn", "delaunay"), spec, 2,
                                                       chunk_frames=1, here=False)]
    for a, b in zip(here, got):
        for f in a:
            np.testing.assert_array_equal(a[f].edges, b[f].edges)
            assert (a[f].efficiency, a[f].components) == (b[f].efficiency, b[f].components)
            assert np.isnan(b[f].range_violation)


def test_a_failing_worker_is_reported():
    frames = _frames(n_frames=3)
    # rgg without a range fails in the worker's first frame
    with pytest.raises(RuntimeError, match="a track worker process failed"):
        list(track_workers.measured_frames(frames, ("rgg",), BuildSpec(), 2, chunk_frames=1,
                                           here=False))
    with pytest.raises(ValueError, match="workers must be >= 2"):
        list(track_workers.measured_frames(frames, ("fmn",), BuildSpec(), 1))


def test_workers_start_only_for_enough_work():
    frames = _frames(n_frames=5, agents=20)
    after_first = sum(len(fr.ids) for fr in frames[1:])
    for start_min, starts in ((after_first + 1, False), (after_first, True)):
        started = []
        out = list(track_workers.measured_frames(frames, ("fmn",), BuildSpec(), 2,
                                                 chunk_frames=2, on_start=started.append,
                                                 start_min=start_min))
        assert started == ([1] if starts else []) and [fr.frame for fr, _ in out] == list(
            range(5))
    # the default: about a second of one core's work
    assert track_workers.START_MIN_AGENT_FRAMES == 150_000


def test_cli_track_workers(tmp_path, monkeypatch):
    frames = _frames(n_frames=12, agents=20)
    monkeypatch.setattr(track_workers, "START_MIN_AGENT_FRAMES", 100)
    path = tmp_path / "t.txt"
    path.write_text("".join(f"{a} {fr.frame} {x!r} {y!r}\n" for fr in frames
                            for a, (x, y) in zip(fr.ids.tolist(), fr.xy.tolist())))
    outs = {}
    for w in ("1", "2"):
        out = tmp_path / f"out{w}"
        res = CliRunner().invoke(cli, ["track", str(path), "--families", "fmn,gabriel",
                                       "--no-plots", "--out", str(out), "--workers", w])
        assert res.exit_code == 0, res.output
        said = "results identical to --workers 1" in res.output
        assert said == (w == "2"), res.output
        with open(out / "frames.csv") as fh:
            outs[w] = [{k: v for k, v in r.items() if k not in TIMING}
                       for r in csv.DictReader(fh)]
        s = json.loads((out / "summary.json").read_text())
        assert s["frames"] == len(frames)
    assert outs["1"] == outs["2"]
    for bad in ("0", "two", "-1"):
        res = CliRunner().invoke(cli, ["track", str(path), "--no-plots", "--out",
                                       str(tmp_path / "x"), "--workers", bad])
        assert res.exit_code == 2 and "--workers must be a whole number >= 1 or auto" in \
            res.output, res.output


def test_provenance_holds_the_options_not_the_per_frame_columns(tmp_path):
    """provenance.json's config names --columns as given (it once held every per-frame
    column, growing with the file) and the workers."""
    from fmnbench.motion.track_report import track_and_save

    frames = _frames(n_frames=4, agents=20)
    path = tmp_path / "t.txt"
    path.write_text("".join(f"{fr.frame} {a} {x!r} {y!r}\n" for fr in frames
                            for a, (x, y) in zip(fr.ids.tolist(), fr.xy.tolist())))
    track_and_save(path, tmp_path / "o", columns="frame,id,x,y", families=("fmn",),
                   animation_frames=0)
    cfg = json.loads((tmp_path / "o" / "provenance.json").read_text())["config"]
    assert cfg["columns"] == "frame,id,x,y" and cfg["workers"] == 1


def test_workers_end_when_the_run_fails(monkeypatch):
    """An error in the caller's bookkeeping mid-run ends the worker processes at once."""
    stopped = []
    stop = track_workers._Worker.stop

    def recorded(self):
        stop(self)
        stopped.append(self.proc.poll())

    monkeypatch.setattr(track_workers._Worker, "stop", recorded)
    monkeypatch.setattr(track_workers, "measured_frames",
                        functools.partial(track_workers.measured_frames, here=False))

    def on_row(row):
        if row["frame"] == 3:
            raise KeyError("stop here")

    with pytest.raises(KeyError, match="stop here"):
        run_track(_frames(), ("fmn",), workers=2, chunk_frames=2, on_row=on_row)
    assert len(stopped) == 1 and stopped[0] is not None  # ended, reaped


def test_auto_workers_every_core_unless_busy():
    assert track_workers.auto_workers(2, load=0.2) == 2
    assert track_workers.auto_workers(2, load=1.49) == 2
    assert track_workers.auto_workers(2, load=1.5) == 1
    assert track_workers.auto_workers(8, load=3.0) == 8
    assert track_workers.auto_workers(1, load=0.0) == 1
    assert track_workers.auto_workers(4) in (1, 4)  # the machine's own load average


def test_large_frames_make_short_chunks(monkeypatch):
    """Chunks end once they hold CHUNK_AGENTS agents; the frames still come back in order."""
    monkeypatch.setattr(track_workers, "CHUNK_AGENTS", 50)  # 3 frames of 19-20 agents
    frames = _frames(n_frames=9, agents=20)
    sent = []
    send = track_workers._Worker.__init__

    def spy(self, *a, **k):
        send(self, *a, **k)
        real = self.conn.send
        self.conn.send = lambda msg: (sent.append(msg), real(msg))[1]

    monkeypatch.setattr(track_workers._Worker, "__init__", spy)
    out = [fr.frame for fr, _ in track_workers.measured_frames(
        frames, ("fmn",), BuildSpec(), 2, chunk_frames=8, here=False)]
    assert out == list(range(9))
    sizes = [len(m[1]) for m in sent if isinstance(m, tuple) and len(m) == 2]
    assert sizes and max(sizes) == 3 and sum(sizes) == 9  # frame 0 alone, then chunks of 3
