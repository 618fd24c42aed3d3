"""Test-wide settings: on CI (``CI=true``) hypothesis draws the same examples every run, so a
green or red result is reproducible; locally it explores new examples each run."""

from __future__ import annotations

import os

from hypothesis import settings

settings.register_profile("ci", derandomize=True, print_blob=True)
if os.environ.get("CI", "").lower() in ("1", "true", "yes"):
    settings.load_profile("ci")
