"""Animations of a model's components, and the same sweeps as marker recordings.

A *sweep* of component k moves its score from the minimum to the maximum training score and
back, every other component at zero score, and decodes each frame with
:meth:`gnome.Model.inverse_transform`. With ``n_frames`` frames, frame ``t`` has the score

    s_t = (1 - w_t) * score_min + w_t * score_max,   w_t = (1 - cos(2 pi t / n_frames)) / 2,

so frame 0 sits exactly at the minimum, frame ``n_frames / 2`` exactly at the maximum, the motion
slows down at both ends, and the last frame leads smoothly back into the first (a loop).

The same sweep is drawn as a GIF (:func:`animation_images`, :func:`write_gif`): frontal
(lateral-vertical) and profile (anterior-vertical) views side by side for 3-D data, one
midsagittal panel (anterior-vertical) for 2-D data, axes labelled by direction, the mesh
over the markers drawn at each frame over the neutral face (every score zero) in grey. And it is
written as a marker recording (:func:`sweep_recording`, then :func:`gnome.io.write_c3d` or
:func:`gnome.io.write_trc`) with the model's marker names, at the GIF's frame rate, so it plays
in Mokka, Blender or Vicon tools. :func:`model_animations` gives all of it for every component of
a model, over the model's one mesh (:func:`gnome.mesh.model_triangles`, the mesh of Figure 3 and
of the explorer page too).

Coordinates are the model's: mm, in the head frame the model was fitted in, in the anatomical
frame of :mod:`gnome.axes` (lateral + towards the speaker's left, anterior, vertical; 2-D:
anterior, vertical).

matplotlib and Pillow are imported only by the functions that draw, so the sweeps and the
file names (:func:`component_slug`) are at hand without loading them.
"""

from __future__ import annotations

import io
import os
import re
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .files import atomic_path
from .mesh import (
    AXIS_LABELS_2D,
    AXIS_LABELS_3D,
    FRONTAL,
    FRONTAL_TITLE,
    MIDSAGITTAL,
    MIDSAGITTAL_TITLE,
    PROFILE,
    PROFILE_TITLE,
    as_triangles,
    mesh_edges,
    model_triangles,
)
from .recording import Recording

__all__ = [
    "FRAME_DURATION_MS",
    "SWEEP_FRAMES",
    "ComponentAnimation",
    "Sweep",
    "SweepFigure",
    "animation_images",
    "component_slug",
    "component_sweep",
    "gif_bytes",
    "model_animations",
    "sweep_recording",
    "sweep_scores",
    "write_gif",
]

#: Frames in one cycle minimum -> maximum -> minimum.
SWEEP_FRAMES = 24
#: Display time of each GIF frame. GIF delays are in 1/100 s, so this is a multiple of 10 ms;
#: one cycle of 24 frames lasts 1.92 s, and the C3D/TRC exports run at 1000 / 80 = 12.5 Hz.
FRAME_DURATION_MS = 80
#: Resolution of the GIF frames (dots per inch of a figure about 5 x 3 inches).
ANIMATION_DPI = 72
#: Colours in the GIF's one palette, shared by every frame.
GIF_COLORS = 32

_MESH_COLOR = "#0072B2"
_NEUTRAL_COLOR = "#B0B0B0"


def component_slug(index: int, name: str) -> str:
    """File name of component ``index`` (0-based): its number from 1 and its name, lower case,
    every run of other characters than a-z and 0-9 made one hyphen.

    >>> component_slug(0, "jaw open/close")
    '1-jaw-open-close'
    """
    if isinstance(index, bool) or not isinstance(index, (int, np.integer)) or index < 0:
        raise ValueError(f"component_slug: index must be an integer >= 0, got {index!r}")
    words = re.sub(r"[^a-z0-9]+", "-", str(name).lower()).strip("-")
    return f"{int(index) + 1}-{words}" if words else str(int(index) + 1)


def sweep_scores(score_min: float, score_max: float, n_frames: int = SWEEP_FRAMES) -> np.ndarray:
    """Scores of one cycle minimum -> maximum -> minimum (formula in the module notes).

    Parameters
    ----------
    score_min, score_max : float
        The component's minimum and maximum training score.
    n_frames : int
        Frames in the cycle, even and at least 2, so that frame ``n_frames // 2`` is the maximum.

    Returns
    -------
    scores : ndarray, shape (n_frames,)
        ``scores[0] == score_min`` and ``scores[n_frames // 2] == score_max`` exactly.
    """
    if isinstance(n_frames, bool) or not isinstance(n_frames, (int, np.integer)) or n_frames < 2 or n_frames % 2:
        raise ValueError(f"sweep_scores: n_frames must be an even integer >= 2, got {n_frames!r}")
    low, high = float(score_min), float(score_max)
    if not (np.isfinite(low) and np.isfinite(high)) or high < low:
        raise ValueError(f"sweep_scores: need finite score_min <= score_max, got {score_min!r}, {score_max!r}")
    weight = (1.0 - np.cos(2.0 * np.pi * np.arange(n_frames) / n_frames)) / 2.0
    weight[n_frames // 2] = 1.0  # 2 pi t / n_frames rounds near pi: make the maximum exact
    return (1.0 - weight) * low + weight * high


@dataclass(frozen=True, eq=False)
class Sweep:
    """One component moved from its minimum to its maximum training score and back.

    Attributes
    ----------
    component : int
        The component, 0-based.
    name : str
        The component's name in the model.
    scores : ndarray, shape (n_frames,)
        The component's score in each frame (:func:`sweep_scores`).
    positions : ndarray, shape (n_frames, n_markers, n_dims)
        Decoded marker positions, mm: ``inverse_transform`` of the scores, others at zero.
    neutral : ndarray, shape (n_markers, n_dims)
        Marker positions with every score zero.
    markers : list of str
        Marker names, in the order of ``positions`` axis 1.
    rate_hz : float
        Frames per second when the sweep is played (the GIF's and the exports').
    """

    component: int
    name: str
    scores: np.ndarray
    positions: np.ndarray
    neutral: np.ndarray
    markers: list[str]
    rate_hz: float

    @property
    def n_frames(self) -> int:
        return int(self.positions.shape[0])

    @property
    def n_dims(self) -> int:
        return int(self.positions.shape[2])


def component_sweep(
    model, component: int, *, markers: Sequence[str] | None = None, n_dims: int | None = None,
    n_frames: int = SWEEP_FRAMES,
) -> Sweep:
    """The sweep of one component of a fitted model.

    Parameters
    ----------
    model : gnome.Model
        Fitted, or loaded from a model file (which gives it ``markers_`` and ``n_dims_``).
    component : int
        0-based index of the component.
    markers : sequence of str, optional
        Marker names in column order; default the model file's (``model.markers_``).
    n_dims : int, optional
        Coordinates per marker, 2 or 3; default the model file's (``model.n_dims_``), else 3.
    n_frames : int
        Frames in the cycle (see :func:`sweep_scores`).

    Returns
    -------
    Sweep
    """
    function = "component_sweep"
    if markers is None:
        markers = getattr(model, "markers_", None)
        if not markers:
            raise ValueError(f"{function}: the model names no markers; pass markers=")
    markers = [str(name) for name in markers]
    if n_dims is None:
        n_dims = int(getattr(model, "n_dims_", 3))
    if n_dims not in (2, 3):
        raise ValueError(f"{function}: n_dims must be 2 or 3, got {n_dims!r}")
    n_components = len(model.directions_)
    if len(markers) * n_dims != model.n_vars_:
        raise ValueError(
            f"{function}: {len(markers)} markers x {n_dims} dimensions do not match the model's "
            f"{model.n_vars_} columns"
        )
    if isinstance(component, bool) or not isinstance(component, (int, np.integer)) or not 0 <= component < n_components:
        raise ValueError(f"{function}: component must be an index 0..{n_components - 1}, got {component!r}")
    component = int(component)
    scores = np.zeros((n_frames, n_components))
    scores[:, component] = sweep_scores(model.score_min_[component], model.score_max_[component], n_frames)
    positions = model.inverse_transform(scores).reshape(n_frames, len(markers), n_dims)
    neutral = model.inverse_transform(np.zeros((1, n_components)))[0].reshape(len(markers), n_dims)
    return Sweep(
        component=component,
        name=str(model.component_names_[component]),
        scores=scores[:, component].copy(),
        positions=positions,
        neutral=neutral,
        markers=markers,
        rate_hz=1000.0 / FRAME_DURATION_MS,
    )


def sweep_recording(sweep: Sweep, *, source: str | None = None):
    """The sweep as a :class:`gnome.recording.Recording` (frames, the model's markers, ``sweep.rate_hz``),
    for :func:`gnome.io.write_c3d` and :func:`gnome.io.write_trc`."""
    return Recording(coords=sweep.positions, markers=list(sweep.markers), rate_hz=sweep.rate_hz, source=source)


# --------------------------------------------------------------------------------------------
# Drawing
# --------------------------------------------------------------------------------------------

def _views_and_labels(n_dims: int):
    """The panels ((horizontal, vertical) columns, title) and axis labels of n_dims-D sweeps, as the figures have them."""
    if n_dims == 2:
        return ((MIDSAGITTAL, MIDSAGITTAL_TITLE),), AXIS_LABELS_2D
    return ((FRONTAL, FRONTAL_TITLE), (PROFILE, PROFILE_TITLE)), AXIS_LABELS_3D


def _limits(values: np.ndarray, pad: float = 0.08) -> tuple[float, float]:
    low, high = float(np.min(values)), float(np.max(values))
    span = max(high - low, 1.0)
    return low - pad * span, high + pad * span


class SweepFigure:
    """A figure that shows one frame of a sweep at a time.

    3-D sweeps get a frontal (lateral-vertical) and a profile (anterior-vertical) panel side by
    side, 2-D sweeps one midsagittal (anterior-vertical) panel. Each panel holds the mesh at the neutral face (grey,
    :class:`~matplotlib.collections.LineCollection` labelled "neutral"), the mesh at the current
    frame (labelled "mesh") and the markers at the current frame (the Line2D labelled
    "markers"). Axis limits cover every frame and stay fixed, so the motion is seen against a
    still frame; the layout is settled once, before the first frame.

    Parameters
    ----------
    sweep : Sweep
    triangles : array_like of int, shape (n_triangles, 3)
        The mesh (:func:`gnome.mesh.model_triangles`); may be empty (markers only).
    title : str
        Title above the panels, e.g. the model and the component.
    dpi : float
        Resolution of :meth:`image`.
    """

    def __init__(self, sweep: Sweep, triangles, *, title: str, dpi: float = ANIMATION_DPI):
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.collections import LineCollection
        from matplotlib.figure import Figure

        self.sweep = sweep
        self.dpi = float(dpi)
        self.edges = mesh_edges(as_triangles(triangles, "SweepFigure", len(sweep.markers)))
        self.views, labels = _views_and_labels(sweep.n_dims)
        everything = np.concatenate([sweep.neutral[None], sweep.positions]).reshape(-1, sweep.n_dims)
        limits = {axis: _limits(everything[:, axis]) for axis in range(sweep.n_dims)}
        up = sweep.n_dims - 1
        vertical_span = limits[up][1] - limits[up][0]
        panel_height = 2.6
        widths = [panel_height * (limits[view[0]][1] - limits[view[0]][0]) / vertical_span for view, _ in self.views]
        # A midsagittal plane is much wider than tall: keep the panel at most 6 inches wide.
        scale = min(1.0, 6.0 / sum(widths))
        widths = [width * scale for width in widths]
        self.figure = Figure(figsize=(max(sum(widths) + 1.2, 3.6), panel_height * scale + 1.1), dpi=self.dpi,
                             layout="constrained")
        FigureCanvasAgg(self.figure)  # rendered by Agg, whatever backend pyplot would pick
        grid = self.figure.add_gridspec(1, len(self.views), width_ratios=widths)
        self.panels = []
        for column, (view, view_title) in enumerate(self.views):
            axes = self.figure.add_subplot(grid[0, column])
            horizontal, vertical = view
            axes.add_collection(LineCollection(self._segments(sweep.neutral, view), colors=_NEUTRAL_COLOR,
                                               linewidths=0.8, label="neutral", zorder=1))
            mesh = LineCollection(self._segments(sweep.positions[0], view), colors=_MESH_COLOR, linewidths=1.0,
                                  label="mesh", zorder=2)
            axes.add_collection(mesh)
            (points,) = axes.plot(sweep.positions[0, :, horizontal], sweep.positions[0, :, vertical],
                                  linestyle="none", marker="o", markersize=2.5, color=_MESH_COLOR, label="markers",
                                  zorder=3)
            axes.set_xlim(*limits[horizontal])
            axes.set_ylim(*limits[vertical])
            axes.set_aspect("equal", adjustable="box")
            axes.tick_params(labelsize=6)
            axes.set_xlabel(labels[horizontal], fontsize=7)
            axes.set_ylabel(labels[vertical], fontsize=7)
            axes.set_title(view_title, fontsize=8)
            axes.grid(True, color="#EEEEEE", linewidth=0.5, zorder=0)
            self.panels.append((axes, mesh, points, view))
        self.title = str(title)
        self._width = max(len(f"{score:+.1f}") for score in sweep.scores)
        self.heading = self.figure.suptitle(self._heading(0), fontsize=8)
        # Settle the layout once, then freeze it so no frame shifts; the moving artists are drawn
        # over a copy of everything else (blitting), which is rendered only once.
        self.figure.canvas.draw()
        self.figure.set_layout_engine("none")
        self._moving = [self.heading] + [artist for _, mesh, points, _ in self.panels for artist in (mesh, points)]
        for artist in self._moving:
            artist.set_animated(True)
        self.figure.canvas.draw()
        self._background = self.figure.canvas.copy_from_bbox(self.figure.bbox)
        self.frame = 0

    def _segments(self, points: np.ndarray, view) -> np.ndarray:
        return points[self.edges][:, :, list(view)]

    def _heading(self, frame: int) -> str:
        sweep = self.sweep
        return (
            f"{self.title}\nscore {sweep.scores[frame]:+{self._width}.1f} "
            f"(training range {sweep.scores.min():+.1f} to {sweep.scores.max():+.1f})"
        )

    def show(self, frame: int) -> None:
        """Move the mesh and markers of every panel to frame ``frame`` of the sweep."""
        if not 0 <= frame < self.sweep.n_frames:
            raise ValueError(f"SweepFigure.show: frame must be 0..{self.sweep.n_frames - 1}, got {frame!r}")
        points = self.sweep.positions[frame]
        for _, mesh, markers, view in self.panels:
            mesh.set_segments(self._segments(points, view))
            markers.set_data(points[:, view[0]], points[:, view[1]])
        self.heading.set_text(self._heading(frame))
        self.frame = frame

    def image(self):
        """The figure as it stands, rendered at ``dpi``: a :class:`PIL.Image.Image` in RGB."""
        from PIL import Image

        canvas = self.figure.canvas
        canvas.restore_region(self._background)
        for artist in self._moving:
            self.figure.draw_artist(artist)
        rgba = np.asarray(canvas.buffer_rgba())
        return Image.fromarray(rgba[:, :, :3].copy(), mode="RGB")


def animation_images(sweep: Sweep, triangles, *, title: str, dpi: float = ANIMATION_DPI) -> list:
    """Every frame of the sweep drawn by :class:`SweepFigure`, as RGB :class:`PIL.Image.Image`s."""
    figure = SweepFigure(sweep, triangles, title=title, dpi=dpi)
    images = []
    for frame in range(sweep.n_frames):
        figure.show(frame)
        images.append(figure.image())
    return images


def gif_bytes(images: Sequence, *, duration_ms: int = FRAME_DURATION_MS, colors: int = GIF_COLORS) -> bytes:
    """An endlessly looping GIF of ``images`` (RGB, all the same size), ``duration_ms`` per frame.

    All frames share one palette of at most ``colors`` colours (median cut over all frames, no
    dithering), so the result depends only on the pixels: the same images give the same bytes
    (a GIF holds no date, and none is written).
    """
    from PIL import Image

    images = list(images)
    if not images:
        raise ValueError("gif_bytes: no images")
    sizes = {image.size for image in images}
    if len(sizes) != 1:
        raise ValueError(f"gif_bytes: the images differ in size: {sorted(sizes)}")
    if duration_ms < 10 or duration_ms % 10:
        raise ValueError(f"gif_bytes: duration_ms must be a multiple of 10 (GIF counts 1/100 s), got {duration_ms}")
    width, height = images[0].size
    strip = Image.new("RGB", (width, height * len(images)))
    for number, image in enumerate(images):
        strip.paste(image.convert("RGB"), (0, height * number))
    palette = strip.quantize(colors=colors, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE)
    frames = [image.convert("RGB").quantize(palette=palette, dither=Image.Dither.NONE) for image in images]
    stream = io.BytesIO()
    frames[0].save(
        stream, format="GIF", save_all=True, append_images=frames[1:], duration=duration_ms, loop=0,
        optimize=False, disposal=1,
    )
    return stream.getvalue()


def write_gif(path: str | os.PathLike, images: Sequence, *, duration_ms: int = FRAME_DURATION_MS) -> None:
    """Write :func:`gif_bytes` of ``images`` to ``path``, atomically (temporary name, then rename)."""
    data = gif_bytes(images, duration_ms=duration_ms)
    with atomic_path(path) as temporary:
        temporary.write_bytes(data)


@dataclass(frozen=True, eq=False)
class ComponentAnimation:
    """One component's animation, ready to be written.

    Attributes
    ----------
    slug : str
        The file name stem of the component (:func:`component_slug`), e.g. ``"1-jaw-open-close"``.
    title : str
        ``"{model name}: component {k}, {component name}"``: the GIF's heading and the
        recordings' source.
    sweep : Sweep
    images : list of PIL.Image.Image
        The GIF's frames (:func:`animation_images`), for :func:`write_gif`.
    recording : gnome.recording.Recording
        The sweep as marker recording (:func:`sweep_recording`), for :func:`gnome.io.write_c3d`
        and :func:`gnome.io.write_trc`.
    n_triangles : int
        Triangles of the mesh drawn.
    """

    slug: str
    title: str
    sweep: Sweep
    images: list
    recording: Recording
    n_triangles: int


def model_animations(model, *, name: str, triangles=None, dpi: float = ANIMATION_DPI):
    """The animation of every component of a model, one at a time, over the model's one mesh.

    Parameters
    ----------
    model : gnome.Model
        Loaded from a model file (which gives it ``markers_`` and ``n_dims_``).
    name : str
        The model's name, first in every title.
    triangles : sequence of [str, str, str], or str or path, optional
        The mesh from config (triangles by marker names, or a triangle file); default the
        neutral face's (:func:`gnome.mesh.model_triangles`).
    dpi : float
        Resolution of the GIF frames.

    Yields
    ------
    ComponentAnimation
        In component order; the mesh is checked before the first is drawn.
    """
    mesh = model_triangles(model, triangles)
    for component, component_name in enumerate(model.component_names_):
        sweep = component_sweep(model, component)
        title = f"{name}: component {component + 1}, {sweep.name}"
        yield ComponentAnimation(
            slug=component_slug(component, component_name),
            title=title,
            sweep=sweep,
            images=animation_images(sweep, mesh, title=title, dpi=dpi),
            recording=sweep_recording(sweep, source=title),
            n_triangles=len(mesh),
        )
