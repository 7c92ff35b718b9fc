"""Argument types shared by the scripts in ``tools/`` (argparse ``type=`` callables)."""

from __future__ import annotations

import argparse


def seeds(text: str) -> list[int]:
    """``"1,2,3"`` -> ``[1, 2, 3]``; anything else is a one-line usage error."""
    try:
        values = [int(s) for s in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected comma-separated integers, got {text!r}"
        ) from None
    if any(s < 0 for s in values):
        raise argparse.ArgumentTypeError(f"seeds must be >= 0, got {text!r}")
    return values
