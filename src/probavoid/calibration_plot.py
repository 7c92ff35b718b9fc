"""The calibration plot: coverage of the k-sigma region against the horizon, nominal line.

Built on :class:`matplotlib.figure.Figure` directly (no ``pyplot``, no screen needed), like
:mod:`probavoid.plot`. Input: results of :func:`probavoid.calibration.evaluate_model`.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from matplotlib.figure import Figure

__all__ = ["plot_calibration"]

_STYLE = {"paper": ("tab:red", "s"), "calibrated": ("tab:blue", "o")}


def plot_calibration(
    results: Mapping[str, Mapping[str, Any]], title: str = "Calibration"
) -> Figure:
    """Coverage vs horizon for each labelled result (shaded: its 95 % interval, when the
    result has ``coverage_ci95``), the nominal coverage as a line and a ±3
    percentage-point band around it.

    Parameters
    ----------
    results : label -> an :func:`~probavoid.calibration.evaluate_model` result (needs
        ``coverage`` keyed by horizon and ``nominal``; ``dt`` labels the time axis).
    """
    if not results:
        raise ValueError("results: nothing to plot")
    fig = Figure(figsize=(6.4, 4.2), layout="constrained")
    ax = fig.add_subplot()
    nominal = float(next(iter(results.values()))["nominal"])
    horizons: list[int] = []
    band_label = "95 % interval (by track)"
    for label, res in results.items():
        hs = sorted(int(h) for h in res["coverage"])
        horizons = hs if len(hs) > len(horizons) else horizons
        color, marker = _STYLE.get(label, ("tab:gray", "^"))
        ax.plot(hs, [res["coverage"][str(h)] for h in hs], marker=marker, color=color,
                label=f"{label} (NLL {res.get('nll', float('nan')):.2f})")
        ci = res.get("coverage_ci95")
        if ci:
            ax.fill_between(hs, [ci[str(h)][0] for h in hs], [ci[str(h)][1] for h in hs],
                            color=color, alpha=0.15, lw=0, label=band_label)
            band_label = "_nolegend_"  # one legend entry for all the bands
    ax.axhline(nominal, color="black", lw=1.0, ls="--", label=f"nominal {nominal:.3f}")
    ax.axhspan(nominal - 0.03, nominal + 0.03, color="black", alpha=0.08, lw=0, label="±3 pp")
    ax.set_xlabel("horizon h (steps)")
    ax.set_ylabel("coverage of the k-sigma region")
    ax.set_ylim(0.0, 1.0)
    if horizons:
        ax.set_xticks(horizons)
    ax.set_title(title)
    ax.legend(loc="lower left", fontsize=8)
    ax.grid(alpha=0.3)
    return fig
