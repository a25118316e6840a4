"""The guide inspection sheet: what the experimenter saw at one step of a guided model.

At each step the paper's experimenter synthesized the plain first component of the residual
from its minimum to its maximum score and picked the guide of the next component by looking at
it (Section 3.2). A sheet draws that component at its two extremes over the mean shape, and
beside it the share of the residual's variance the plain component and every candidate guide
would explain, with the guide the configuration chose marked (numbers from
:func:`gnome.inspection.inspect_guides`).
"""

from __future__ import annotations

import textwrap
from collections.abc import Iterable, Sequence

import numpy as np
import pandas as pd
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from ..mesh import as_points, as_triangles, head_origin
from .extremes import frame_face_axes
from .panels import face_views, padded_range, planar_panel_height, view_segments
from .variance import significant

__all__ = ["PLAIN_LABEL", "plot_inspection_step", "share_label"]

#: The bar of the plain first component (its label in the bar chart).
PLAIN_LABEL = "plain first component"
# Extremes wide and light, the mean shape thin and dark on top (as in Figure 3).
_MIN_COLOR = "#56B4E9"
_MAX_COLOR = "#E69F00"
_NEUTRAL_COLOR = "#1A1A1A"
_PLAIN_COLOR = "#7F7F7F"
_CHOSEN_COLOR = "#D55E00"
_GUIDE_SET_COLOR = "#0072B2"
_POOL_COLOR = "#9DC3E6"
_PANEL_HEIGHT = 3.2
_MIN_PANEL_WIDTH = 1.9
#: Smallest width (inches) of the faces' side of a sheet, for its title and legend.
_MIN_FACE_WIDTH = 4.4
_BAR_WIDTH = 4.6
_SHARE_COLUMNS = ("name", "source", "markers", "axes", "explained", "chosen_by_config")


def share_label(share: float) -> str:
    """A share (0..1) as the sheet writes it: percent to three significant digits, "no variance left" for NaN."""
    return f"{significant(100.0 * share)} %" if np.isfinite(share) else "no variance left"


def _candidate_label(name: str, markers: Sequence[str], axes) -> str:
    where = ", ".join(str(m) for m in markers)
    if isinstance(axes, str) and axes:
        where += f"; {axes}"
    return f"{name} ({where})"


def _check_shares(shares, function):
    if not isinstance(shares, pd.DataFrame):
        raise ValueError(f"{function}: shares must be a DataFrame with columns {list(_SHARE_COLUMNS)}")
    missing = [column for column in _SHARE_COLUMNS if column not in shares.columns]
    if missing:
        raise ValueError(f"{function}: shares lacks columns {missing} (it has {list(shares.columns)})")
    chosen = shares[shares["chosen_by_config"].astype(bool)]
    if len(chosen) != 1:
        raise ValueError(f"{function}: shares must mark exactly one candidate chosen_by_config, got {len(chosen)}")
    explained = shares["explained"].to_numpy(dtype=float)
    finite = explained[np.isfinite(explained)]
    if np.any((finite < -1e-9) | (finite > 1 + 1e-9)):
        raise ValueError(f"{function}: shares' explained must be fractions 0..1, got {explained.tolist()}")
    return shares.reset_index(drop=True), str(chosen["name"].iloc[0])


def plot_inspection_step(neutral, low, high, shares: pd.DataFrame, triangles, *, step: int, n_steps: int,
                         plain_share: float, remaining: float, title: str, previous: Sequence[str] = (),
                         score_range: tuple[float, float] | None = None, markers: Sequence[str] | None = None,
                         reference_markers: Iterable[str] = (), alignment_method: str | None = None,
                         profile_triangles=None) -> Figure:
    """One inspection sheet: the plain first component of the residual at step ``step``, and the candidates.

    Left, the mean shape (thin, dark) over the positions the plain first component of the
    residual predicts at its minimum score (light blue) and at its maximum score (orange), in a
    frontal and a profile view (one midsagittal view for 2-D data), in head-centred mm
    (:func:`gnome.mesh.head_origin`). Right, one bar per candidate guide: the share of the
    residual's variance its component would explain, largest first, under the plain first
    component's bar (grey); the guide the configuration chose at this step is red and its label
    says so, the guide set's other guides are blue and candidates from ``guide_candidates`` only
    are pale blue. Every bar is labelled with its share in percent, to three significant digits.

    Parameters
    ----------
    neutral, low, high : array_like, shape (n_markers, 3) or (n_markers, 2)
        The mean shape, and the mean shape plus the plain component at its minimum and maximum
        score (mm, anatomical axes).
    shares : DataFrame
        One row per candidate: ``name``, ``source`` ("guide set", "candidates" or "guide set
        and candidates"), ``markers`` (list of names), ``axes`` (str or None), ``explained``
        (fraction of the residual's variance, NaN where the guide columns have none left) and
        ``chosen_by_config`` (exactly one True).
    triangles : array_like of int, shape (n_triangles, 3)
        The mesh of the frontal view (of the midsagittal plane for 2-D data), e.g.
        :func:`gnome.mesh.model_triangles` of the model: the mesh of Figure 3.
    step, n_steps : int, this step (1-based) and the model's number of components.
    plain_share : float, the share of the residual's variance the plain component explains.
    remaining : float, the share of the data's variance left in the residual at this step.
    title : str, what the sheet is of, e.g. "guide set 'paper': guided-cubic (degree 3)".
    previous : sequence of str, the names of the components before this step (``step - 1`` of them).
    score_range : (float, float), optional, the plain component's minimum and maximum score (mm), for the legend.
    markers, reference_markers, alignment_method
        For the origin of the coordinates, as :func:`gnome.mesh.head_origin` takes them.
    profile_triangles : array_like of int, optional
        The mesh of the profile view; default :func:`gnome.mesh.profile_mesh` of ``neutral``.

    Returns
    -------
    Figure
        ``figure.axes[:-1]`` the face panels (frontal and profile, or midsagittal), each with the
        LineCollections labelled "minimum score", "maximum score" and "neutral"; ``figure.axes[-1]``
        the bar chart, its bars in drawing order from the top (the plain component first) with
        ``get_label()`` the candidate's name (:data:`PLAIN_LABEL` for the plain component) and
        its value labels in ``texts``.
    """
    function = "plot_inspection_step"
    neutral = as_points(neutral, "neutral", function, dims=(2, 3))
    n_markers, dims = neutral.shape
    low = as_points(low, "low", function, n_markers=n_markers, dims=dims)
    high = as_points(high, "high", function, n_markers=n_markers, dims=dims)
    triangles = as_triangles(triangles, function, n_markers)
    shares, chosen = _check_shares(shares, function)
    if not 1 <= int(step) <= int(n_steps):
        raise ValueError(f"{function}: step must be from 1 to n_steps ({n_steps}), got {step}")
    previous = [str(name) for name in previous]
    if len(previous) != int(step) - 1:
        raise ValueError(f"{function}: previous must name the {int(step) - 1} components before step {step}, "
                         f"got {len(previous)} names")
    if markers is not None:
        markers = [str(name) for name in markers]
        if len(markers) != n_markers:
            raise ValueError(f"{function}: markers must name the {n_markers} markers of neutral, got {len(markers)}")
    origin, origin_description = head_origin(
        neutral, markers, list(reference_markers), alignment_method=alignment_method
    )
    centred, low, high = neutral - origin, low - origin, high - origin

    views, axis_labels = face_views(neutral, triangles, function=function, profile_triangles=profile_triangles)
    up = dims - 1
    everything = np.concatenate([centred, low, high])
    limits = {axis: padded_range(everything[:, axis]) for axis in range(dims)}
    vertical_span = float(np.diff(limits[up])[0])
    height = planar_panel_height(_PANEL_HEIGHT, float(np.diff(limits[0])[0]), vertical_span, dims == 2)
    # A view narrower than the smallest panel (the frontal view of midline EMA sensors) is widened
    # around its centre, so equal aspect keeps the panel readable instead of shrinking it to a sliver.
    for view, *_ in views:
        low_limit, high_limit = limits[view[0]]
        half = max(high_limit - low_limit, _MIN_PANEL_WIDTH * vertical_span / height) / 2.0
        centre = (low_limit + high_limit) / 2.0
        limits[view[0]] = (centre - half, centre + half)
    widths = [height * float(np.diff(limits[view[0]])[0]) / vertical_span for view, *_ in views]
    face_width = max(sum(widths) + 0.9 * len(views), _MIN_FACE_WIDTH)
    figure_width = face_width + _BAR_WIDTH + 2.4
    figure = Figure(figsize=(figure_width, max(height, 2.6) + 2.8), layout="constrained")
    face, bars = figure.subfigures(1, 2, width_ratios=[face_width, _BAR_WIDTH + 2.4])
    grid = face.add_gridspec(1, len(views), width_ratios=widths)
    for column, (view, view_title, edges, shown) in enumerate(views):
        axes = face.add_subplot(grid[0, column])
        _draw_face(axes, view, edges, shown, centred, low, high)
        frame_face_axes(axes, view, limits, view_title, axis_labels)
    # Titles and the legend's title wrapped to the width they have, so they stay on the canvas.
    characters = max(int(face_width * 72 / (0.6 * 9)) - 4, 24)
    face.suptitle(
        textwrap.fill(f"plain first component of the residual ({share_label(plain_share)} of its variance)",
                      width=characters),
        fontsize=9, fontweight="bold",
    )
    low_label, high_label = "minimum score", "maximum score"
    if score_range is not None:
        low_label += f" ({significant(score_range[0])} mm)"
        high_label += f" ({significant(score_range[1])} mm)"
    handles = [
        Line2D([], [], color=_MIN_COLOR, linewidth=2.4, marker="o", markersize=3.5, label=low_label),
        Line2D([], [], color=_MAX_COLOR, linewidth=2.4, marker="o", markersize=3.5, label=high_label),
        Line2D([], [], color=_NEUTRAL_COLOR, linewidth=0.7, marker="o", markersize=1.8, label="mean shape"),
    ]
    characters = max(int(face_width * 72 / (0.55 * 7.5)) - 4, 24)
    face.legend(handles=handles, loc="outside lower center", ncols=3 if len(views) > 1 else 1, fontsize=7.5,
                frameon=False, title=textwrap.fill(f"mm from the origin: {origin_description}", width=characters),
                title_fontsize=7.5)
    _draw_shares(bars, shares, plain_share)
    residual = "the centred data" if step == 1 else f"what {', '.join(previous)} leave{'s' if step == 2 else ''}"
    residual = textwrap.fill(f"residual: {residual}, {share_label(remaining)} of the data's variance",
                             width=max(int(figure_width * 72 / (0.55 * 10)) - 6, 40))
    figure.suptitle(f"{title}\nstep {step} of {n_steps}: the configuration chose {chosen!r}\n{residual}",
                    fontsize=10)
    return figure


def _draw_face(axes, view, edges, shown, neutral, low, high) -> None:
    horizontal, vertical = view
    layers = [
        ("minimum score", low, _MIN_COLOR, 2.4, 3.5, 2),
        ("maximum score", high, _MAX_COLOR, 2.4, 3.5, 3),
        ("neutral", neutral, _NEUTRAL_COLOR, 0.7, 1.8, 4),
    ]
    for label, points, color, width, size, zorder in layers:
        axes.add_collection(LineCollection(view_segments(points, edges, view), colors=color, linewidths=width,
                                           capstyle="round", zorder=zorder, label=label))
        axes.plot(points[shown, horizontal], points[shown, vertical], linestyle="none", marker="o",
                  markersize=size, markeredgewidth=0, color=color, zorder=zorder, label=f"_{label} markers")


def _draw_shares(subfigure, shares, plain_share) -> None:
    """Horizontal bars, the plain component on top, then the candidates by share, largest first."""
    axes = subfigure.add_subplot()
    explained = shares["explained"].to_numpy(dtype=float)
    order = sorted(range(len(shares)), key=lambda i: (-explained[i] if np.isfinite(explained[i]) else np.inf, i))
    labels, values, colors, names = [PLAIN_LABEL], [plain_share], [_PLAIN_COLOR], [PLAIN_LABEL]
    chosen_position = None
    for index in order:
        row = shares.iloc[index]
        text = _candidate_label(row["name"], row["markers"], row["axes"])
        if bool(row["chosen_by_config"]):
            text = f"{text}\n[chosen by the configuration]"
            color = _CHOSEN_COLOR
            chosen_position = len(labels)
        else:
            color = _POOL_COLOR if row["source"] == "candidates" else _GUIDE_SET_COLOR
        labels.append(text)
        values.append(explained[index])
        colors.append(color)
        names.append(str(row["name"]))
    positions = np.arange(len(values))
    for position, value, color, name in zip(positions, values, colors, names):
        axes.barh(position, value * 100.0 if np.isfinite(value) else 0.0, color=color, height=0.7,
                  label=name, zorder=2)
        axes.text(min(value * 100.0, 100.0) + 1.5 if np.isfinite(value) else 1.5, position, share_label(value),
                  va="center", ha="left", fontsize=7.5, zorder=3)
    axes.set_yticks(positions, labels, fontsize=7.5)
    tick = axes.get_yticklabels()[chosen_position]
    tick.set_fontweight("bold")
    tick.set_color(_CHOSEN_COLOR)
    axes.invert_yaxis()
    axes.set_xlim(0.0, 118.0)
    axes.set_xticks(np.arange(0, 101, 20))
    axes.tick_params(axis="x", labelsize=7)
    axes.set_xlabel("share of the residual's variance (%)", fontsize=8)
    axes.grid(True, axis="x", color="#E5E5E5", linewidth=0.6, zorder=0)
    axes.set_axisbelow(True)
    axes.set_title("variance each component would explain", fontsize=9, fontweight="bold")
    handles = [
        Patch(color=_PLAIN_COLOR, label="plain (no guide)"),
        Patch(color=_CHOSEN_COLOR, label="chosen"),
        Patch(color=_GUIDE_SET_COLOR, label="guide set, not used yet"),
    ]
    if (shares["source"] == "candidates").any():
        handles.append(Patch(color=_POOL_COLOR, label="guide_candidates"))
    subfigure.legend(handles=handles, loc="outside lower center", ncols=len(handles), fontsize=7.5, frameon=False)
