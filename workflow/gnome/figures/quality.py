"""Figures of the data's quality: marker availability per utterance, and the residual of the
rigid head alignment."""

from __future__ import annotations

from collections.abc import Iterable

import matplotlib
import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle

from .tables import FRACTION_TOLERANCE, check_frame

__all__ = ["plot_alignment_residual", "plot_availability"]

_DROPPED_COLOR = "#C0392B"


def plot_availability(availability: pd.DataFrame, kept_markers: Iterable[str],
                      kept_utterances: Iterable[str]) -> Figure:
    """Heatmap of marker availability per utterance, with dropped markers and utterances marked.

    Parameters
    ----------
    availability : DataFrame, shape (n_utterances, n_markers)
        Indexed by utterance, one column per marker; values are the fraction (0..1) of frames in
        which the marker is present after gap filling (NaN is drawn grey).
    kept_markers : iterable of str
        Markers kept for modelling; each must be a column of ``availability``.
    kept_utterances : iterable of str
        Utterances kept for modelling; each must be in the index of ``availability``.

    Returns
    -------
    Figure
        ``figure.axes[0]`` holds the heatmap (markers on x, utterances on y, in the order of
        ``availability``), ``figure.axes[1]`` its colour bar. Dropped markers and utterances
        are hatched and have red tick labels; the title counts what is kept.
    """
    function = "plot_availability"
    if not isinstance(availability, pd.DataFrame):
        raise TypeError(f"{function}: availability must be a pandas DataFrame, got {type(availability).__name__}")
    if availability.shape[0] == 0 or availability.shape[1] == 0:
        raise ValueError(f"{function}: availability must have at least one utterance and one marker, "
                         f"got shape {availability.shape}")
    markers = [str(column) for column in availability.columns]
    utterances = [str(index) for index in availability.index]
    for name, labels in (("markers (columns)", markers), ("utterances (index)", utterances)):
        if len(set(labels)) != len(labels):
            raise ValueError(f"{function}: availability has repeated {name}")
    try:
        values = availability.to_numpy(dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{function}: availability must hold numbers (fractions 0..1)") from None
    finite = values[np.isfinite(values)]
    if finite.size and (finite.min() < -FRACTION_TOLERANCE or finite.max() > 1 + FRACTION_TOLERANCE):
        raise ValueError(f"{function}: availability must hold fractions 0..1, got values "
                         f"{finite.min():.4g}..{finite.max():.4g}")
    kept_markers = {str(name) for name in kept_markers}
    kept_utterances = {str(name) for name in kept_utterances}
    for argument, kept, known, where in (
        ("kept_markers", kept_markers, markers, "columns"),
        ("kept_utterances", kept_utterances, utterances, "index"),
    ):
        unknown = sorted(kept.difference(known))
        if unknown:
            raise ValueError(f"{function}: {argument} {', '.join(unknown[:10])} not in the {where} of availability")
    dropped_markers = [index for index, name in enumerate(markers) if name not in kept_markers]
    dropped_utterances = [index for index, name in enumerate(utterances) if name not in kept_utterances]

    n_utterances, n_markers = values.shape
    row_inches = 0.13 if n_utterances <= 60 else 0.11
    column_inches = 0.24
    label_size = 7 if n_utterances <= 60 else 6
    longest_label = max(len(name) for name in utterances)
    width = min(16.0, max(5.5, n_markers * column_inches + 0.06 * longest_label + 2.2))
    height = min(18.0, max(3.5, n_utterances * row_inches + 2.0))
    figure = Figure(figsize=(width, height), layout="constrained")
    axes = figure.add_subplot()
    colormap = matplotlib.colormaps["viridis"].with_extremes(bad="#BBBBBB")
    image = axes.imshow(np.ma.masked_invalid(values), aspect="auto", interpolation="nearest", cmap=colormap,
                        vmin=0.0, vmax=1.0)
    hatch_style = dict(fill=False, hatch="////", edgecolor=_DROPPED_COLOR, linewidth=0.0, alpha=0.8)
    for column in dropped_markers:
        axes.add_patch(Rectangle((column - 0.5, -0.5), 1.0, n_utterances, label="_dropped marker", **hatch_style))
    for row in dropped_utterances:
        axes.add_patch(Rectangle((-0.5, row - 0.5), n_markers, 1.0, label="_dropped utterance", **hatch_style))
    axes.set_xticks(np.arange(n_markers), markers, rotation=90, fontsize=label_size)
    axes.set_yticks(np.arange(n_utterances), utterances, fontsize=label_size)
    for index in dropped_markers:
        axes.get_xticklabels()[index].set_color(_DROPPED_COLOR)
    for index in dropped_utterances:
        axes.get_yticklabels()[index].set_color(_DROPPED_COLOR)
    axes.tick_params(length=2, pad=1)
    axes.set_xlabel("marker")
    axes.set_ylabel("utterance")
    colorbar = figure.colorbar(image, ax=axes, shrink=min(1.0, 6.0 / height), pad=0.01)
    colorbar.set_label("fraction of frames present")
    axes.set_title(
        f"Marker availability after gap filling: kept {len(markers) - len(dropped_markers)} markers "
        f"x {len(utterances) - len(dropped_utterances)} utterances\n"
        f"(of {len(markers)} x {len(utterances)}; dropped ones hatched, labels in red)",
        fontsize=9,
    )
    return figure


def plot_alignment_residual(residual: pd.DataFrame, *, threshold_mm: float | None = None) -> Figure:
    """Rigid-alignment residual of the head reference markers over all frames, with its histogram.

    Parameters
    ----------
    residual : DataFrame
        Columns ``utterance``, ``frame`` and ``rms_mm``: per frame, the RMS distance (mm) of the
        head reference markers to the reference configuration after the rigid fit. NaN (no fit)
        leaves a gap. Utterances are drawn in order of first appearance, frames sorted within each.
    threshold_mm : float, optional
        Drawn as a dashed horizontal line in both panels; the title then gives the share of frames
        above it.

    Returns
    -------
    Figure
        ``figure.axes[0]`` the residual over the concatenated frames (one Line2D labelled
        "residual"; utterance boundaries as faint vertical lines), ``figure.axes[1]`` the
        histogram; further axes may hold utterance names on top.
    """
    function = "plot_alignment_residual"
    check_frame(residual, "residual", ["utterance", "frame", "rms_mm"], function)
    if threshold_mm is not None and not (np.isfinite(threshold_mm) and threshold_mm >= 0):
        raise ValueError(f"{function}: threshold_mm must be a finite number >= 0 or None, got {threshold_mm}")
    table = residual.loc[:, ["utterance", "frame", "rms_mm"]].copy()
    table["utterance"] = table["utterance"].astype(str)
    rms = pd.to_numeric(table["rms_mm"], errors="coerce")
    if (rms.isna() & table["rms_mm"].notna()).any():
        raise ValueError(f"{function}: column 'rms_mm' must be numeric")
    table["rms_mm"] = rms.astype(float)
    if table.duplicated(["utterance", "frame"]).any():
        first = table.loc[table.duplicated(["utterance", "frame"])].iloc[0]
        raise ValueError(f"{function}: residual has more than one row for utterance '{first['utterance']}', "
                         f"frame {first['frame']}")
    order = {name: position for position, name in enumerate(pd.unique(table["utterance"]))}
    table["_order"] = table["utterance"].map(order)
    table = table.sort_values(["_order", "frame"], kind="stable").reset_index(drop=True)
    values = table["rms_mm"].to_numpy()
    finite = values[np.isfinite(values)]
    if finite.size == 0:
        raise ValueError(f"{function}: column 'rms_mm' has no finite value")
    if finite.min() < 0:
        raise ValueError(f"{function}: column 'rms_mm' must be >= 0, got {finite.min():.4g}")
    frames = np.arange(len(table))
    starts = np.flatnonzero(np.r_[True, table["_order"].to_numpy()[1:] != table["_order"].to_numpy()[:-1]])

    figure = Figure(figsize=(10.0, 3.8), layout="constrained")
    grid = figure.add_gridspec(1, 2, width_ratios=[4.5, 1.0])
    series = figure.add_subplot(grid[0, 0])
    histogram = figure.add_subplot(grid[0, 1], sharey=series)
    for start in starts[1:]:
        series.axvline(start - 0.5, color="#CCCCCC", linewidth=0.5, zorder=1)
    series.plot(frames, values, color="#0072B2", linewidth=0.6, label="residual", zorder=2)
    series.set_xlim(-0.5, len(frames) - 0.5)
    series.set_xlabel(f"frame (concatenated over {len(starts)} utterances)")
    series.set_ylabel("reference RMS residual (mm)")
    if len(starts) <= 40:
        ends = np.r_[starts[1:], len(frames)]
        top = series.secondary_xaxis("top")
        top.set_ticks((starts + ends - 1) / 2.0, list(order), rotation=90, fontsize=6)
        top.tick_params(length=0)
    histogram_edges = np.histogram_bin_edges(finite, bins=int(np.clip(np.sqrt(finite.size), 10, 60)))
    histogram.hist(finite, bins=histogram_edges, orientation="horizontal", color="#0072B2", alpha=0.8)
    histogram.set_xlabel("number of frames")
    histogram.tick_params(labelleft=False)
    median, percentile_95 = np.median(finite), np.percentile(finite, 95)
    title = f"Head alignment residual: median {median:.2f} mm, 95th percentile {percentile_95:.2f} mm"
    if threshold_mm is not None:
        for axes in (series, histogram):
            axes.axhline(threshold_mm, color=_DROPPED_COLOR, linestyle="--", linewidth=1.0, zorder=3,
                         label=f"threshold {threshold_mm:g} mm" if axes is series else "_threshold")
        above = np.mean(finite > threshold_mm)
        title += f", {100.0 * above:.1f} % of frames above {threshold_mm:g} mm"
        series.legend(fontsize=8, loc="upper right")
    n_missing = int(np.sum(~np.isfinite(values)))
    if n_missing:
        title += f" ({n_missing} frame{'s' if n_missing > 1 else ''} without fit)"
    series.set_ylim(bottom=0.0)
    figure.suptitle(title, fontsize=10)
    return figure
