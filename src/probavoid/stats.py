"""How sure a rate is: exact binomial intervals for the per-planner rates of a bench.

A suite's rates are counts over a finite number of episodes. At the rates that matter for
safety, a few per thousand, the count itself is a handful, and "0 collisions in 1000" only
says that the rate is below about 0.37 % (the "rule of three"). Every rate in a bench
summary therefore comes with its 95 % Clopper–Pearson interval, ``<status>_ci95``: the
exact interval, which never falls outside ``[0, 1]`` and covers the true rate at least 95 %
of the time for every rate and sample size (conservative, unlike the normal approximation,
which gives ``[0, 0]`` for a zero count).
"""

from __future__ import annotations

from scipy.stats import binomtest

from probavoid._checks import positive_int

__all__ = ["CONFIDENCE", "rate_interval"]

#: Confidence level of the ``*_ci95`` intervals in bench summaries.
CONFIDENCE = 0.95


def rate_interval(count: int, total: int, confidence: float = CONFIDENCE) -> list[float]:
    """Clopper–Pearson interval ``[low, high]`` for a rate of ``count`` in ``total`` trials.

    ``total = 0``: ``[0, 1]`` (nothing is known). A list, so that it is JSON as it is.
    """
    count = positive_int(count, "count", allow_zero=True)
    total = positive_int(total, "total", allow_zero=True)
    if count > total:
        raise ValueError(f"count: must not exceed total ({count} > {total})")
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence: must be in (0, 1), got {confidence!r}")
    if total == 0:
        return [0.0, 1.0]
    ci = binomtest(count, total).proportion_ci(confidence_level=confidence, method="exact")
    return [float(ci.low), float(ci.high)]
