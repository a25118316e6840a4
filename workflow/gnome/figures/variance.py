"""The variance figures of the paper: cumulative variance explained (Figure 4), the variance of
single components (Figure 5) and the share of the remaining variance each explains (Figure 6).

Metrics are fractions 0..1 in the input and are drawn as percent. Model lines and bar
containers are labelled with the model's display label (:data:`gnome.figures.style.MODEL_LABELS`),
so tests find them.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from ..claim_numbers import PAPER_RELATIVE_VARIANCE
from .style import line_per_model, model_colors, model_figure, model_label, model_markers, ordered_models
from .tables import FRACTION_TOLERANCE, check_fraction, metrics_table

__all__ = [
    "PAPER_LABEL",
    "PAPER_RELATIVE_VARIANCE",
    "plot_component_variance",
    "plot_cumulative_variance",
    "plot_relative_variance",
    "significant",
]


def plot_cumulative_variance(metrics: pd.DataFrame) -> Figure:
    """Cumulative variance explained against the number of components, one line per model (Fig. 4).

    The paper's claims about Figure 4 compare the models with plain PCA at each number of
    components, by differences of a few tenths of a percentage point that the cumulative curves
    cannot show. A second panel below therefore draws each model's difference from plain PCA
    (``plain-linear``) in percentage points, with plain PCA itself as the zero line.

    Parameters
    ----------
    metrics : DataFrame
        Columns ``model``, ``components`` (1..K) and ``variance_explained``: the fraction (0..1)
        of the original marker variance explained by the first ``components`` components.

    Returns
    -------
    Figure
        ``figure.axes[0]``: one Line2D per model, labelled with its display label, y = 100 x
        variance_explained in component order. ``figure.axes[1]`` (only when ``plain-linear`` is
        in ``metrics``): one Line2D per other model, labelled with its display label, at the
        components it shares with plain PCA, y = 100 x (variance_explained of the model - that of
        plain PCA), in percentage points; and a dashed zero line labelled "_plain PCA".
    """
    function = "plot_cumulative_variance"
    table = metrics_table(metrics, ["variance_explained"], function)
    check_fraction(table["variance_explained"].to_numpy(), "variance_explained", function)
    baseline_model = "plain-linear"
    others = [model for model in ordered_models(table["model"]) if model != baseline_model]
    with_difference = baseline_model in set(table["model"]) and bool(others)
    figure = Figure(figsize=(6.4, 6.2 if with_difference else 4.0), layout="constrained")
    if with_difference:
        axes, difference = figure.subplots(2, 1, sharex=True, gridspec_kw={"height_ratios": [3, 2]})
    else:
        axes, difference = figure.add_subplot(), None
    for panel in (axes, difference):
        if panel is not None:
            panel.grid(True, axis="y", color="#E5E5E5", linewidth=0.6, zorder=0)
            panel.set_axisbelow(True)
    line_per_model(axes, table, "variance_explained", 100.0)
    axes.set_ylabel("cumulative variance explained (%)")
    low = np.nanmin(100.0 * table["variance_explained"].to_numpy())
    axes.set_ylim(max(0.0, np.floor(low / 10.0) * 10.0 - 5.0), 101.0)
    axes.axhline(100.0, color="#999999", linewidth=0.6, linestyle=":", zorder=1)
    axes.set_title("Cumulative variance explained")
    if difference is not None:
        axes.tick_params(labelbottom=True)  # each panel readable on its own
        baseline = table[table["model"] == baseline_model].set_index("components")["variance_explained"]
        colors, markers = model_colors(table["model"]), model_markers(ordered_models(table["model"]))
        difference.axhline(0.0, color=colors[baseline_model], linestyle="--", linewidth=1.2, zorder=1,
                           label=f"_{model_label(baseline_model)}")
        for model in others:
            rows = table[table["model"] == model].set_index("components")["variance_explained"]
            shared = [component for component in rows.index if component in baseline.index]
            difference.plot(
                shared,
                100.0 * (rows[shared].to_numpy() - baseline[shared].to_numpy()),
                color=colors[model],
                marker=markers[model],
                markersize=5,
                linewidth=1.6,
                label=model_label(model),
            )
        difference.set_xticks(np.unique(table["components"]))
        difference.set_xlabel("number of components")
        difference.set_ylabel(f"difference from {model_label(baseline_model)}\n(percentage points)")
        difference.set_title(f"Difference from {model_label(baseline_model)} (dashed line)", fontsize=10)
    return figure


def significant(value: float, digits: int = 3) -> str:
    """``value`` written with ``digits`` significant digits, trailing zeros kept, never in
    scientific notation: 0.7342 -> "0.734", 1.0 -> "1.00", 12.345 -> "12.3", 0 -> "0.00"."""
    value = float(value)
    if not np.isfinite(value):
        return ""
    if value == 0:
        return f"{0.0:.{digits - 1}f}"
    decimals = max(digits - 1 - int(np.floor(np.log10(abs(value)))), 0)
    # Rounding may carry into a new leading digit (9.996 -> 10.0): count the digits again.
    rounded = round(value, decimals)
    if rounded != 0:
        decimals = max(digits - 1 - int(np.floor(np.log10(abs(rounded)))), 0)
    return f"{value:.{decimals}f}"


def _grouped_bars(axes, table: pd.DataFrame, column: str, groups: Sequence[int], scale: float,
                  *, value_labels: bool) -> None:
    models = ordered_models(table["model"])
    colors = model_colors(models)
    width = 0.8 / len(models)
    positions = np.arange(len(groups), dtype=float)
    for number, model in enumerate(models):
        rows = table[table["model"] == model].set_index("components")[column]
        heights = np.array([scale * rows[group] if group in rows.index else np.nan for group in groups])
        container = axes.bar(
            positions + (number - (len(models) - 1) / 2) * width,
            heights,
            width=width,
            color=colors[model],
            edgecolor="white",
            linewidth=0.5,
            label=model_label(model),
            zorder=2,
        )
        if value_labels:
            # Three significant digits: the paper's Figure 5 compares components of a few tenths
            # of a percent, which one decimal would round together.
            axes.bar_label(container, labels=[significant(height) for height in heights], fontsize=7,
                           padding=2, rotation=90)
    axes.set_xticks(positions, [str(group) for group in groups])
    axes.set_xlim(-0.6, len(groups) - 0.4)


def plot_component_variance(metrics: pd.DataFrame, components: Sequence[int] = (5, 6)) -> Figure:
    """Variance carried by chosen components, grouped bars per component and model (Fig. 5).

    Parameters
    ----------
    metrics : DataFrame
        Columns ``model``, ``components`` and ``component_variance``: the fraction (0..1) of the
        original marker variance carried by that component alone.
    components : sequence of int
        Component numbers (1-based) to show; each must be in ``metrics`` for some model. A model
        lacking one gets no bar there (height NaN).

    Returns
    -------
    Figure
        One BarContainer per model in ``figure.axes[0].containers``, labelled with its display
        label, heights = 100 x component_variance in the order of ``components``; above each bar
        its height as text with three significant digits (:func:`significant`), e.g. "0.734".
    """
    function = "plot_component_variance"
    table = metrics_table(metrics, ["component_variance"], function)
    check_fraction(table["component_variance"].to_numpy(), "component_variance", function)
    try:
        components = [int(component) for component in components]
    except (TypeError, ValueError):
        raise ValueError(f"{function}: components must be whole numbers, got {components!r}") from None
    if not components:
        raise ValueError(f"{function}: components is empty")
    missing = [component for component in components if component not in set(table["components"])]
    if missing:
        raise ValueError(
            f"{function}: components {missing} are not in metrics "
            f"(it has components {sorted(set(table['components']))})"
        )
    figure, axes = model_figure(width=max(5.5, 2.6 + 1.5 * len(components)), height=4.0)
    _grouped_bars(axes, table, "component_variance", components, 100.0, value_labels=True)
    axes.set_xlabel("component")
    axes.set_ylabel("variance of the component\n(% of original variance)")
    # Room above the tallest bar for its upright value label.
    axes.set_ylim(0.0, axes.get_ylim()[1] * 1.22)
    axes.legend(title="model", fontsize=8, title_fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    names = [str(component) for component in components]
    joined = names[0] if len(names) == 1 else f"{', '.join(names[:-1])} and {names[-1]}"
    axes.set_title(f"Variance of component{'s' if len(names) > 1 else ''} {joined}")
    return figure


#: Legend label of the paper's values in Figure 6.
PAPER_LABEL = "paper, PCA (approx.)"


def plot_relative_variance(metrics: pd.DataFrame, *,
                           paper: dict[int, float] | None = PAPER_RELATIVE_VARIANCE) -> Figure:
    """Share of the remaining variance each component explains, grouped bars (Fig. 6).

    Parameters
    ----------
    metrics : DataFrame
        Columns ``model``, ``components`` and ``relative_variance``: the fraction (0..1) of the
        variance left by the previous components that this component explains.
    paper : dict of int to float, optional
        Values to mark for comparison, component number to fraction (0..1); by default the
        paper's approximate values for plain PCA (:data:`PAPER_RELATIVE_VARIANCE`). Components
        not in ``metrics`` are left out; None marks nothing.

    Returns
    -------
    Figure
        One BarContainer per model, labelled with its display label, heights = 100 x
        relative_variance for components 1..K (NaN where a model lacks a component), a dashed
        horizontal line at 50 %, and one Line2D labelled :data:`PAPER_LABEL` (markers only) with
        x = the bar group positions (component - 1) and y = 100 x ``paper`` at those components.
    """
    function = "plot_relative_variance"
    table = metrics_table(metrics, ["relative_variance"], function)
    check_fraction(table["relative_variance"].to_numpy(), "relative_variance", function)
    groups = sorted(set(table["components"]))
    n_bars = len(groups) * len(set(table["model"]))
    figure, axes = model_figure(width=float(np.clip(3.0 + 0.18 * n_bars, 7.4, 13.0)))
    _grouped_bars(axes, table, "relative_variance", groups, 100.0, value_labels=False)
    axes.axhline(50.0, color="#444444", linestyle="--", linewidth=1.0, zorder=3, label="half of the remaining")
    if paper is not None:
        try:
            marks = {int(component): float(value) for component, value in dict(paper).items()}
        except (TypeError, ValueError):
            raise ValueError(f"{function}: paper must map component numbers to fractions 0..1, got {paper!r}") from None
        values = np.array(list(marks.values()))
        if not np.all(np.isfinite(values)) or np.any(values < 0) or np.any(values > 1 + FRACTION_TOLERANCE):
            raise ValueError(f"{function}: paper must map component numbers to fractions 0..1, got {paper!r}")
        shown = [component for component in groups if component in marks]
        # A black bar across the whole group, so it reads against every model's bar.
        axes.plot([groups.index(component) for component in shown], [100.0 * marks[c] for c in shown],
                  linestyle="none", marker="_", markersize=40, markeredgewidth=2.2, color="#111111",
                  zorder=4, label=PAPER_LABEL)
    handles, labels = axes.get_legend_handles_labels()
    # The paper's wide bar marker would overflow the legend: list it as a short black line.
    handles = [Line2D([], [], color="#111111", linewidth=2.2) if label == PAPER_LABEL else handle
               for handle, label in zip(handles, labels)]
    axes.legend(handles, labels, title="model", fontsize=8, title_fontsize=8, loc="upper left",
                bbox_to_anchor=(1.01, 1.0))
    axes.set_xlabel("component")
    axes.set_ylabel("share of the remaining variance (%)")
    axes.set_ylim(0.0, 100.0)
    axes.set_title("Variance each component explains, as a share of the variance\nleft by the previous components")
    return figure
