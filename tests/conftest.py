"""Test-wide settings: hypothesis runs derandomized (same examples every run), so the suite
is reproducible on CI; set HYPOTHESIS_PROFILE=explore locally to search new examples."""

import os

from hypothesis import settings

settings.register_profile("ci", derandomize=True, deadline=None, print_blob=True)
settings.register_profile("explore", deadline=None, max_examples=500)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))
