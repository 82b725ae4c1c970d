"""Every random stream descends from one root seed through :class:`numpy.random.SeedSequence`.

A stream is named by its *purpose*; the purpose's index in :data:`PURPOSES` is its spawn key
under the root seed, and a trial index, when given, the key below that::

    stream(seed, purpose, trial) == SeedSequence(seed).spawn(..)[purpose].spawn(..)[trial]

The table is kept in one place so that no two purposes can share a key; new purposes are
appended (never inserted), so the streams of existing ones, hence their numbers, never change.
"""

from __future__ import annotations

import numpy as np

#: Named purposes of the random streams, in spawn-key order (append only).
PURPOSES = ("scenario_robots", "sweep", "claims_uniform", "claims_scenario", "claims_clustered",
            "claims_tree", "claims_scale", "bootstrap", "paper_r",
            "motion_runs", "resilience")
PURPOSES += ("wide_area", "wide_area_pairs")  # fmnbench routing (issue 23)
PURPOSES += ("motion_kinds",)  # fig7's motion-kinds study (issue 21)
PURPOSES += ("topology",)  # reproduce topology (issue 20)


def stream(seed: int, purpose: str, trial: int | None = None) -> np.random.SeedSequence:
    """The SeedSequence of ``purpose`` (one of :data:`PURPOSES`), and of its ``trial``-th child."""
    if purpose not in PURPOSES:
        raise ValueError(f"unknown random stream purpose {purpose!r}; "
                         f"choose one of {', '.join(PURPOSES)}")
    # SeedSequence(seed, spawn_key=(p, t)) is exactly SeedSequence(seed).spawn(..)[p].spawn(..)[t]
    key = (PURPOSES.index(purpose),) if trial is None else (PURPOSES.index(purpose), int(trial))
    return np.random.SeedSequence(int(seed), spawn_key=key)


def rng(seed: int, purpose: str, trial: int | None = None) -> np.random.Generator:
    """A generator on :func:`stream`."""
    return np.random.default_rng(stream(seed, purpose, trial))
