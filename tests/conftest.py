"""Shared pytest configuration."""

import os

from hypothesis import settings

# CI replays the same examples every run (a failure found once is found again, and a green
# run is reproducible); locally hypothesis explores new examples each time.
settings.register_profile("ci", derandomize=True, print_blob=True)
if os.environ.get("CI", "").lower() not in ("", "0", "false"):
    settings.load_profile("ci")
