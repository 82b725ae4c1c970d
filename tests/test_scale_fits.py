"""When scale's slopes are growth rates: >= 3 sizes, >= 10x span, not overhead-dominated."""

import numpy as np
import pytest

from fmnbench.cli.scale import slopes_line
from fmnbench.experiments import scale as S
from fmnbench.experiments.scale_fits import slope_fits, slope_note


def _per_n(ns, **stages):
    """Per-N records with time t(N) = c N^p for each stage=(c, p)."""
    return [{"n": n, "median_s": {k: c * n ** p for k, (c, p) in stages.items()}} for n in ns]


def test_wide_linear_fit_is_asymptotic():
    per_n = _per_n((1000, 10000, 100000), fmm=(1e-6, 1.0), direct=(1e-9, 2.0))
    fits = slope_fits(per_n, S.fit_slopes(per_n))
    for k, p in (("fmm", 1.0), ("direct", 2.0)):
        f = fits[k]
        assert f["slope"] == pytest.approx(p) and f["asymptotic"] and f["why"] is None
        assert (f["n_min"], f["n_max"], f["sizes"]) == (1000, 100000, 3)
    assert slope_note(fits) is None


@pytest.mark.parametrize("ns, stage, why", [
    ((1000, 100000), (1e-6, 1.0), "2 sizes (< 3)"),
    ((1000, 2000, 5000), (1e-6, 1.0), "N spans 5x (< 10x)"),
    ((1000, 3000, 10000), (1e-3, 0.1), "slope < 0.5: fixed overheads dominate"),
])
def test_fits_that_are_not_growth_rates(ns, stage, why):
    per_n = _per_n(ns, tree=stage, fmm=(1e-6, 1.0))
    fits = slope_fits(per_n, S.fit_slopes(per_n))
    assert not fits["tree"]["asymptotic"] and fits["tree"]["why"] == why
    note = slope_note(fits)
    assert note.startswith("slopes marked * (tree") and "not asymptotic" in note
    # fmm shares the N set: only the span / size rules can flag it too
    assert fits["fmm"]["asymptotic"] == (len(ns) >= 3 and ns[-1] / ns[0] >= 10)


def test_a_fit_still_bending_is_not_a_growth_rate():
    # fixed costs flatten the small sizes: local slopes 0.09 then 1.91, overall fit about 1
    per_n = [{"n": n, "median_s": {"fmm": t}} for n, t in
             ((1000, 0.010), (3000, 0.011), (10000, 0.1))]
    fit = slope_fits(per_n, S.fit_slopes(per_n))["fmm"]
    assert fit["slope"] > 0.5 and not fit["asymptotic"]
    assert fit["slope_largest_two"] == pytest.approx(np.log(0.1 / 0.011) / np.log(10 / 3))
    assert fit["why"] == f"slope still bending: {fit['slope_largest_two']:.2f} over the two " \
        "largest N"


def test_a_stage_missing_at_some_n_has_its_own_range():
    per_n = _per_n((1000, 10000, 100000), fmm=(1e-6, 1.0))
    for r in per_n[:1]:
        r["median_s"]["direct"] = 1e-3
    per_n[1]["median_s"]["direct"] = 1e-1
    fits = slope_fits(per_n, S.fit_slopes(per_n))
    assert (fits["direct"]["n_min"], fits["direct"]["n_max"], fits["direct"]["sizes"]) \
        == (1000, 10000, 2)
    line = slopes_line({"slope_fits": fits})
    assert line == ("slopes: fmm 1.00 (N = 1000-100000, 3 sizes), "
                    "direct 2.00* (N = 1000-10000, 2 sizes)")


def test_slopes_line_says_the_range_once():
    per_n = _per_n((1000, 3000, 10000), tree=(1e-3, 0.07), fmm=(1e-6, 1.0))
    line = slopes_line({"slope_fits": slope_fits(per_n, S.fit_slopes(per_n))})
    assert line == "slopes over N = 1000-10000, 3 sizes: tree 0.07*, fmm 1.00"
