"""The streamed trajectory writer against ``np.savez`` of the same arrays (the old output)."""

import zipfile

import numpy as np
import pytest

from fmnbench.motion.trajectories import open_trajectories
from fmnbench.motion.trajectory_writer import TrajectoryWriter


def _frames(n_frames, n, seed=0):
    rng = np.random.default_rng(seed)
    pos = rng.normal(size=(n_frames, n, 2)) * 10.0 ** rng.integers(-3, 4, size=(n_frames, 1, 1))
    frz = rng.random((n_frames, n)) < 0.3
    return pos, frz


def _write(tmp_path, pos, frz, k, dtype=np.float32, flush_every=3):
    w = TrajectoryWriter(tmp_path / "run", len(pos), pos.shape[1], flush_every=flush_every,
                         dtype=dtype)
    for i in range(k):
        w.write(10 * i, pos[i], frz[i])
    extra = dict(final_positions=pos[-1], charges_xy=np.arange(6.0).reshape(3, 2),
                 dt=np.float64(0.05))
    return w.close(tmp_path / "run" / "trajectories.npz", **extra), extra


def _expected(tmp_path, pos, frz, k, dtype, extra):
    """What the old writer gave: ``np.savez`` of the frames as ``dtype``."""
    ref = tmp_path / "ref.npz"
    np.savez(ref, positions=pos[:k].astype(dtype), frozen=frz[:k],
             steps=np.arange(k, dtype=np.int64) * 10, **extra)
    return ref


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
@pytest.mark.parametrize("k", [7, 4, 0])  # all frames; an early stop; none
def test_same_arrays_as_savez(tmp_path, dtype, k):
    pos, frz = _frames(7, 53, seed=k)
    path, extra = _write(tmp_path, pos, frz, k, dtype)
    ref = _expected(tmp_path, pos, frz, k, dtype, extra)
    with np.load(path) as got, np.load(ref) as want:
        assert list(got.files) == list(want.files)  # the same members, in the same order
        for name in want.files:
            assert got[name].dtype == want[name].dtype, name
            assert got[name].shape == want[name].shape, name
            assert np.array_equal(got[name], want[name]), name
    with zipfile.ZipFile(path) as z:
        assert z.testzip() is None  # every member's CRC checks
        assert all(i.compress_type == zipfile.ZIP_STORED for i in z.infolist())
    left = sorted(p.name for p in (tmp_path / "run").iterdir())
    assert left == ["trajectories.npz"]  # scratch files removed


def test_progress_while_running_and_too_many_frames(tmp_path):
    pos, frz = _frames(5, 20)
    w = TrajectoryWriter(tmp_path, 5, 20, flush_every=2)
    assert not (tmp_path / "trajectories.npz").exists()
    for i in range(4):
        w.write(i, pos[i], frz[i])
    assert (tmp_path / "trajectory_progress.txt").read_text().startswith("4 of 5 frames")
    w.write(4, pos[4], frz[4])
    with pytest.raises(ValueError, match="more frames than preallocated"):
        w.write(5, pos[0], frz[0])
    w.close(tmp_path / "trajectories.npz")
    assert not (tmp_path / "trajectory_progress.txt").exists()


def test_track_reads_the_streamed_file(tmp_path):
    """``fmnbench track``'s reader streams the positions member frame by frame."""
    pos, frz = _frames(6, 30, seed=2)
    path, extra = _write(tmp_path, pos, frz, 6, np.float64)
    traj = open_trajectories(path)
    frames = list(traj)
    assert len(frames) == 6
    for i, f in enumerate(frames):
        assert np.array_equal(f.xy, pos[i][f.ids])
    assert np.array_equal(traj.extra, extra["charges_xy"])
