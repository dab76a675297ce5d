"""Shared test configuration.

Hypothesis profiles: ``ci`` (selected by ``.ci/run`` through ``HYPOTHESIS_PROFILE=ci``)
is derandomized, so every CI run tries the same examples and passes or fails the same
way, and prints the reproduction blob of a failure; ``default`` (local runs) keeps
exploring new random examples on every run. A test's own ``@settings`` (e.g.
``max_examples``) still applies on top of the profile.
"""

import os

from hypothesis import settings

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("OMP_NUM_THREADS", "1")

settings.register_profile(
    "ci", derandomize=True, print_blob=True, max_examples=50, deadline=None, database=None
)
settings.register_profile("default", settings.get_profile("default"))
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "default"))
