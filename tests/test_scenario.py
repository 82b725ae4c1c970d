"""Scenario layer and config loading."""

import numpy as np
import pytest

from fmnbench.core.config import Field, load_config
from fmnbench.core.seeds import rng, stream
from fmnbench.motion.scenario import Scenario, load_scenario, scenario_robots


def test_load_scenario_signs_and_counts():
    s = load_scenario()
    xy, q = s.charges()
    assert xy.shape == (len(q), 2)
    assert (s.goals_q < 0).all() and (s.obstacles_q > 0).all()
    assert len(s.obstacles_q) > 50  # extended features made of many small charges
    assert np.abs(s.goals_q).max() > 3 * np.abs(s.goals_q[1:]).max()  # one dominant goal
    assert ((xy >= -1) & (xy <= 1)).all()
    assert s.goals_xy[:, 1].min() > 0  # goal region in the top half


def test_sample_robots_mixture_and_determinism():
    s = load_scenario()
    a = scenario_robots(s, 7, 4000)
    b = scenario_robots(s, 7, 4000)
    assert np.array_equal(a, b)
    assert ((a >= -1) & (a <= 1)).all()
    top = (a[:, 1] > 0).mean()
    assert abs(top - 0.8) < 0.03
    assert not np.array_equal(a, scenario_robots(s, 8, 4000))


def test_streams_are_seedsequence_children():
    ss = np.random.SeedSequence(5).spawn(3)[1].spawn(4)[2]
    assert np.random.default_rng(ss).random() == rng(5, "sweep", 2).random()
    assert stream(5, "sweep").spawn_key == (1,)
    with pytest.raises(ValueError):
        stream(5, "nope")


def test_potential_sign_convention():
    s = Scenario.from_goals_and_obstacles(np.array([[0.0, 0.5]]), np.array([-2.0]),
                                          np.array([[0.0, -0.5]]), np.array([1.0]))
    pts = np.array([[0.3, 0.2], [-0.4, 0.9], [0.1, -0.1]])
    phi, grad, res = s.potential_and_gradient(pts, eps=0.5e-9)
    xy, q = s.charges()
    d = pts[:, None, :] - xy[None, :, :]
    r = np.linalg.norm(d, axis=2)
    want = -(1 / (2 * np.pi)) * (q * np.log(r)).sum(axis=1)
    want_g = -(1 / (2 * np.pi)) * (q[None, :, None] * d / r[..., None] ** 2).sum(axis=1)
    assert np.allclose(phi, want, atol=1e-7)
    assert np.allclose(grad, want_g, atol=1e-6)
    # robots move along -grad phi: towards the goal, away from the obstacle
    x = np.array([[0.0, 0.3]])
    _, g, _ = s.potential_and_gradient(x)
    assert -g[0, 1] > 0
    assert res.tree is not None and len(res.tree.extra_points) == 2


SCHEMA = {"a": Field("int", 1), "t": {"x": Field("float", 0.5)}}


@pytest.mark.parametrize("text, key", [
    ("b = 1\n", "b"), ("a = 'x'\n", "a"), ("[t]\nx = true\n", "t.x"), ("[t]\ny = 2\n", "t.y"),
])
def test_config_errors_name_key_and_file(tmp_path, text, key):
    p = tmp_path / "c.toml"
    p.write_text(text)
    with pytest.raises(ValueError) as e:
        load_config(p, SCHEMA)
    assert f"'{key}'" in str(e.value) and str(p) in str(e.value)


def test_config_defaults(tmp_path):
    p = tmp_path / "c.toml"
    p.write_text("a = 3\n")
    assert load_config(p, SCHEMA) == {"a": 3, "t": {"x": 0.5}}


def test_bad_scenario_file(tmp_path):
    p = tmp_path / "s.toml"
    p.write_text("[[goals]]\nxy = [0.0, 0.5]\nq = 1.0\n")
    with pytest.raises(ValueError, match="goals"):
        load_scenario(p)


def test_dense_scenario_same_charge_more_points():
    from fmnbench.motion.scenario import scenario_path

    toy, dense = load_scenario(), load_scenario(scenario_path("dense"))
    assert dense.name == "dense" and len(dense.obstacles_q) >= 4000
    assert np.isclose(dense.obstacles_q.sum(), toy.obstacles_q.sum())
    assert np.array_equal(dense.goals_xy, toy.goals_xy)


def test_rule_3_fires_with_dense_charges():
    """Many charges refine the tree near the walls into leaves holding one robot whose
    neighbours hold only charges: the paper's rule 3 (red edges) fires there."""
    from fmnbench.core.graph import Kind
    from fmnbench.graphs.fmn_rules import fmn
    from fmnbench.motion.scenario import scenario_path

    counts = {}
    for name in ("toy", "dense"):
        s = load_scenario(scenario_path(name))
        robots = scenario_robots(s, 20190410, 1000)
        _, _, res = s.potential_and_gradient(robots, eps=0.5e-3)
        g = fmn(robots, tree=res.tree)
        counts[name] = int((g.kinds == Kind.ISOLATED).sum())
    assert counts["toy"] == 0 and counts["dense"] > 0


def test_scenario_base_and_bad_names(tmp_path):
    from fmnbench.motion.scenario import scenario_path

    with pytest.raises(ValueError, match="neither"):
        scenario_path("nowhere")
    p = tmp_path / "loop.toml"
    p.write_text('base = "loop.toml"\n')
    with pytest.raises(ValueError, match="itself"):
        load_scenario(p)
