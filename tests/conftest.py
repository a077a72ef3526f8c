"""Settings shared by the test suite."""

from __future__ import annotations

import os

from hypothesis import settings

# The property tests draw the same examples on every run (a run is reproducible, as the project's episodes are);
# HYPOTHESIS_PROFILE=explore draws new ones each run, to look for counterexamples.
settings.register_profile("reproducible", derandomize=True)
settings.register_profile("explore", derandomize=False)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "reproducible"))
