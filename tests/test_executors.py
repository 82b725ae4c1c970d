"""Trial sweeps run by every executor give the same numbers; a Dask worker killed mid-sweep
costs nothing but time (its task is rescheduled)."""

from __future__ import annotations

import os
import signal
import threading
import time

import numpy as np
import pytest

from fmnbench.core.executors import ExecutorSpec
from fmnbench.experiments import sweep as S

SMALL = """
[sweep]
trials = 6
n_points = 70
r_min = 0.2
r_max = 0.9
r_count = 3
"""


def _sweep(tmp_path):
    cfg = tmp_path / "small.toml"
    cfg.write_text(SMALL)
    return S.load_sweep_config(cfg)["sweep"]


def _trial_bytes(folder):
    """Each trial's arrays without its timings (wall times differ between any two runs)."""
    trials = sorted(folder.glob("cache/sweep_*/trials/trial_*.npz"))
    out = []
    for t in trials:
        with np.load(t) as z:
            out.append({k: z[k].tobytes() + str(z[k].dtype).encode() for k in z.files
                        if not k.startswith("time_")})
    return out


def test_bad_executor_specs():
    with pytest.raises(ValueError, match="executor"):
        ExecutorSpec("threads")
    with pytest.raises(ValueError, match="workers"):
        ExecutorSpec("processes", workers=0)
    with pytest.raises(ValueError, match="scheduler"):
        ExecutorSpec("processes", scheduler="tcp://localhost:1")


def test_auto_executor_uses_the_cores_for_enough_trials(monkeypatch):
    from fmnbench.core import executors as E

    monkeypatch.setattr(E, "usable_cores", lambda: 2)
    auto = ExecutorSpec("auto", threads=2)
    few = auto.resolved(2 * E.AUTO_MIN_TASKS_PER_WORKER - 1)
    many = auto.resolved(2 * E.AUTO_MIN_TASKS_PER_WORKER)
    assert (few.kind, few.threads) == ("serial", 2)
    assert (many.kind, many.workers, many.threads) == ("processes", 2, 1)
    monkeypatch.setattr(E, "usable_cores", lambda: 1)
    assert auto.resolved(1000).kind == "serial"
    assert ExecutorSpec("processes", workers=3).resolved(1).workers == 3  # others as given
    with pytest.raises(ValueError, match="workers"):
        ExecutorSpec("auto", workers=2)
    # map() of an unresolved auto spec (studies other than the sweep) runs here, serially
    assert sorted(auto.map(abs, [-1, -2])) == [(-2, 2), (-1, 1)]


def test_auto_cli_default_and_workers_need_an_executor():
    from fmnbench.cli.options import make_executor

    assert make_executor(None, None, None).kind == "auto"
    with pytest.raises(ValueError, match="--workers needs"):
        make_executor(None, 2, None)
    assert make_executor("processes", 2, None).workers == 2


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["processes", "dask"])
def test_executor_matches_serial_byte_for_byte(tmp_path, kind):
    sw = _sweep(tmp_path)
    serial = S.run_sweep(sw, tmp_path / "serial", progress=False)
    other = S.run_sweep(sw, tmp_path / kind, progress=False,
                        executor=ExecutorSpec(kind, workers=2, threads=1))
    assert len(serial) == len(other) == sw["trials"]
    assert _trial_bytes(tmp_path / "serial") == _trial_bytes(tmp_path / kind)


@pytest.mark.slow
def test_killed_dask_worker_is_retried(tmp_path):
    distributed = pytest.importorskip("distributed")
    sw = dict(_sweep(tmp_path), trials=10, n_points=400)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        pids = [n.process.pid for n in cluster.workers.values()]
        trials_dir = tmp_path / "dask"
        killed = []

        def kill_one_when_started():
            deadline = time.monotonic() + 120
            while time.monotonic() < deadline:
                if list(trials_dir.glob("cache/sweep_*/trials/trial_*.npz")):
                    os.kill(pids[0], signal.SIGKILL)
                    killed.append(pids[0])
                    return
                time.sleep(0.05)

        killer = threading.Thread(target=kill_one_when_started, daemon=True)
        killer.start()
        spec = ExecutorSpec("dask", threads=1, scheduler=cluster.scheduler_address)
        got = S.run_sweep(sw, trials_dir, progress=False, executor=spec)
        killer.join(timeout=5)
    assert killed, "no worker was killed (the sweep finished before the first trial landed?)"
    assert len(got) == sw["trials"]
    S.run_sweep(sw, tmp_path / "serial", progress=False)
    assert _trial_bytes(tmp_path / "serial") == _trial_bytes(trials_dir)
