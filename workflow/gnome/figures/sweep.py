"""The sweep figure: variance explained and marker error of a sweep's models, one line per
value of the varied setting."""

from __future__ import annotations

import matplotlib
import pandas as pd
from matplotlib.figure import Figure

__all__ = ["SWEEP_DIMENSIONS", "plot_sweep"]


SWEEP_DIMENSIONS = {"guide_set": "guide set", "degree": "degree", "alignment": "alignment"}


def plot_sweep(summary: pd.DataFrame, *, by: str, fixed: dict) -> Figure:
    """Variance explained and marker error against components, one line per value of ``by``.

    Parameters
    ----------
    summary : DataFrame
        The sweep summary: columns ``alignment``, ``guide_set``, ``degree``, ``components``,
        ``variance_explained`` and ``mean_marker_error_mm`` (in sample), and optionally
        ``heldout_variance_explained`` and ``heldout_mean_marker_error_mm``.
    by : the varied dimension, ``"guide_set"``, ``"degree"`` or ``"alignment"``.
    fixed : the values of the other two dimensions, e.g. ``{"alignment": "kabsch", "degree": 3}``.

    Returns
    -------
    Figure
        Two axes (variance explained in percent, mean marker error in mm); per value of
        ``by`` a solid in-sample line labelled with the value, and a dashed held-out line
        labelled ``"_held out <value>"`` where held-out columns exist.
    """
    function = "plot_sweep"
    if by not in SWEEP_DIMENSIONS:
        raise ValueError(f"{function}: by must be one of {list(SWEEP_DIMENSIONS)}, got {by!r}")
    needed = [*SWEEP_DIMENSIONS, "components", "variance_explained", "mean_marker_error_mm"]
    missing = [c for c in needed if c not in summary.columns]
    if missing:
        raise ValueError(f"{function}: summary is missing column(s) {missing}")
    expected = set(SWEEP_DIMENSIONS) - {by}
    if set(fixed) != expected:
        raise ValueError(f"{function}: fixed must give {sorted(expected)}, got {sorted(fixed)}")
    table = summary
    for key, value in fixed.items():
        table = table[table[key].astype(str) == str(value)]
    if table.empty:
        raise ValueError(f"{function}: no rows of the summary have {fixed}")
    values = list(dict.fromkeys(table[by].tolist()))
    figure = Figure(figsize=(10.0, 4.2), layout="constrained")
    axes_ve, axes_error = figure.subplots(1, 2)
    colors = matplotlib.colormaps["tab10"].colors
    heldout = "heldout_variance_explained" in table.columns
    for number, value in enumerate(values):
        rows = table[table[by] == value].sort_values("components")
        color = colors[number % len(colors)]
        for axes, column, scale in (
            (axes_ve, "variance_explained", 100.0),
            (axes_error, "mean_marker_error_mm", 1.0),
        ):
            axes.plot(rows["components"], scale * rows[column], "-o", color=color, markersize=3.5,
                      linewidth=1.4, label=str(value))
            if heldout and f"heldout_{column}" in rows.columns:
                axes.plot(rows["components"], scale * rows[f"heldout_{column}"], "--", color=color,
                          linewidth=1.0, label=f"_held out {value}")
    for axes in (axes_ve, axes_error):
        axes.set_xlabel("number of components")
        axes.grid(True, alpha=0.3)
        axes.xaxis.get_major_locator().set_params(integer=True)
    axes_ve.set_ylabel("variance explained (%)")
    axes_error.set_ylabel("mean marker error (mm)")
    axes_error.set_ylim(bottom=0.0)
    axes_ve.legend(title=SWEEP_DIMENSIONS[by], fontsize="small", ncol=1 + len(values) // 6)
    held = "; dashed: held out" if heldout else ""
    setting = ", ".join(f"{SWEEP_DIMENSIONS[k]} {v}" for k, v in fixed.items())
    figure.suptitle(f"Sweep over {SWEEP_DIMENSIONS[by]}s ({setting}); solid: in sample{held}")
    return figure
