"""Test-wide settings: under CI (``CI`` set), hypothesis draws the same examples on every
run, so a red CI is a regression, not a new random find (locally it keeps exploring)."""

from __future__ import annotations

import os

from hypothesis import settings

settings.register_profile("ci", derandomize=True, print_blob=True)
if os.environ.get("CI"):
    settings.load_profile("ci")
