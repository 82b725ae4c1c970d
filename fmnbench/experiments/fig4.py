"""Figure 4: RG(r) and RFMN(r) of the scenario robots."""

from __future__ import annotations

from .fig34 import run_pair

NAME = "fig4"


def run(out, config=None, quick=False, trials=None, seed=None, progress=True,
        scenario=None) -> dict:
    summary = run_pair(NAME, ("rg", "rfmn"), out, config, quick, seed, scenario)
    return {"summary": summary}
