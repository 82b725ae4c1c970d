"""Figure 3: RGG(r) and RD(r) of the scenario robots."""

from __future__ import annotations

from .fig34 import run_pair

NAME = "fig3"


def run(out, config=None, quick=False, trials=None, seed=None, progress=True,
        scenario=None) -> dict:
    summary = run_pair(NAME, ("rgg", "rd"), out, config, quick, seed, scenario)
    return {"summary": summary}
