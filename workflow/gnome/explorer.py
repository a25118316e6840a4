"""The model explorer: one self-contained HTML page per model that decodes it in the browser.

The page (:func:`explorer_page`) embeds the model file (format ``gnome-model`` version 1), the
face mesh and the encoded score trajectories of some utterances, and decodes the model in
JavaScript exactly as :meth:`gnome.Model.inverse_transform` does::

    positions = mean + sum over components k of basis_k(score_k) @ coefficients_k
    basis_k(s) = [1, z, c**2, ..., c**degree],  z = (s - score_mean) / score_std,
    c = z clipped to [(score_min - score_mean) / score_std, (score_max - score_mean) / score_std]

with the powers formed as numpy's ``vander`` forms them (``c**j = c**(j-1) * c``), so the
positions it draws agree with Python's to rounding (far below 1e-9 mm). It needs no network
and no server: the JavaScript, the styles and every number are inline.

The page has a slider per component (labelled with the component's name, spanning its training
score range, with the component's own share of the variance and the cumulative share beside
it), the mesh drawn frontal (lateral against vertical) and profile (anterior against
vertical) or, for 2-D data, in one midsagittal panel (anterior against vertical), each panel
captioned with its directions, and a play button that animates the chosen utterance's encoded trajectory. For tests
and for scripting it exposes ``window.gnomeExplorer``: ``positions()`` (the decoded marker
coordinates currently drawn, n_markers lists of n_dims numbers), ``scores()``,
``setScores([...])``, ``decode([...])``, ``state()`` (scores, positions, utterance and frame
at once), ``play()``, ``stop()`` and ``selectUtterance(name)``.

The HTML and JavaScript live in the package data file ``explorer_template.html``.
"""

from __future__ import annotations

import html
import json
import math
from importlib import resources

import numpy as np

from .mesh import (
    AXIS_LABELS_2D,
    AXIS_LABELS_3D,
    FRONTAL_TITLE,
    MIDSAGITTAL_TITLE,
    PROFILE_TITLE,
    as_triangles,
    model_triangles,
)
from .model import Model

__all__ = ["DEFAULT_MAX_FRAMES", "PLAYBACK_RATE_HZ", "build_explorer", "explorer_page", "trajectories_from_frames"]

#: At most this many frames of encoded trajectories are embedded in a page (whole utterances,
#: in the order of the frames file), so a long session does not make a page of many megabytes.
DEFAULT_MAX_FRAMES = 20000
#: Playback rate of a page whose frames file does not record the capture's frame rate.
PLAYBACK_RATE_HZ = 100.0
#: Share of each axis' span added on both sides of the drawn area.
_PAD = 0.06
#: The placeholders of the template, ``@@NAME@@``, each occurring at least once.
_SLOTS = ("TITLE", "SUMMARY", "CONTROLS", "UTTERANCES", "MODEL", "MESH", "TRAJECTORIES", "VIEW")


def _template() -> str:
    return resources.files("gnome").joinpath("explorer_template.html").read_text(encoding="utf-8")


def _json_for_script(value) -> str:
    """``value`` as compact JSON that can sit inside a ``<script>`` element unchanged.

    ``<``, ``>`` and ``&`` only occur inside JSON strings, where their ``\\u`` escapes mean the
    same, so ``JSON.parse`` (and :func:`json.loads`) give back exactly ``value``; no ``</script>``
    or ``<!--`` can appear. Every character beyond ASCII is a ``\\u`` escape too (U+2028 and
    U+2029 among them, line breaks to older JavaScript). The page's code puts the names it reads
    from them into the page only through ``textContent``.
    """
    text = json.dumps(value, separators=(",", ":"), ensure_ascii=True, allow_nan=False)
    return text.replace("<", "\\u003c").replace(">", "\\u003e").replace("&", "\\u0026")


def _check_trajectories(trajectories, n_components: int) -> list[dict]:
    if isinstance(trajectories, (str, bytes, dict)):
        raise ValueError("explorer_page: trajectories must be a list of (utterance, frames, scores) tuples")
    checked, seen = [], set()
    for position, entry in enumerate(trajectories):
        if not isinstance(entry, (tuple, list)) or len(entry) != 3:
            raise ValueError(
                f"explorer_page: trajectories[{position}] must be a tuple (utterance, frames, scores), got {entry!r:.80}"
            )
        name, frames, scores = entry
        name = str(name)
        if name in seen:
            raise ValueError(f"explorer_page: utterance {name!r} is given twice in trajectories")
        seen.add(name)
        scores = np.asarray(scores, dtype=np.float64)
        frames = np.asarray(frames)
        if scores.ndim != 2 or scores.shape[1] != n_components or scores.shape[0] == 0:
            raise ValueError(
                f"explorer_page: utterance {name!r}: scores must have shape (n_frames >= 1, {n_components}), "
                f"got {scores.shape}"
            )
        if not np.isfinite(scores).all():
            raise ValueError(f"explorer_page: utterance {name!r}: scores hold NaN or infinite values")
        if frames.shape != (scores.shape[0],) or not np.issubdtype(frames.dtype, np.integer):
            raise ValueError(
                f"explorer_page: utterance {name!r}: frames must be {scores.shape[0]} integer frame numbers, "
                f"got shape {frames.shape} of dtype {frames.dtype}"
            )
        checked.append({"name": name, "frame": frames.astype(np.int64).tolist(), "scores": scores.tolist()})
    if not checked:
        raise ValueError("explorer_page: trajectories is empty; give at least one utterance to play")
    return checked


def _bounds(model: Model, trajectories: list[dict], n_markers: int, n_dims: int) -> list[list[float]]:
    """Per axis, the range the page draws: every embedded frame and every component's extremes."""
    n_components = len(model.directions_)
    extremes = np.zeros((2 * n_components + 1, n_components))
    for k in range(n_components):
        extremes[1 + 2 * k, k] = model.score_min_[k]
        extremes[2 + 2 * k, k] = model.score_max_[k]
    scores = np.concatenate([extremes, *[np.asarray(t["scores"]) for t in trajectories]])
    points = model.inverse_transform(scores).reshape(-1, n_markers, n_dims)
    low, high = points.min(axis=(0, 1)), points.max(axis=(0, 1))
    pad = _PAD * np.maximum(high - low, 1.0)
    return [[float(a), float(b)] for a, b in zip(low - pad, high + pad)]


def _controls(document: dict) -> str:
    """The slider of each component, with its name, range and variance shares."""
    rows = []
    previous = 0.0
    for k, component in enumerate(document["components"]):
        cumulative = float(component["variance_explained"])
        share = cumulative - previous
        previous = cumulative
        name = html.escape(str(component["name"]))
        low, high = repr(float(component["score_min"])), repr(float(component["score_max"]))
        rows.append(
            f'<div class="component" data-component="{k}">\n'
            f'<label for="score-{k}">{name}</label>\n'
            f'<input type="range" id="score-{k}" data-component="{k}" min="{low}" max="{high}" step="any" value="0">\n'
            f'<output id="value-{k}" for="score-{k}">0</output>\n'
            f'<span class="variance" id="variance-{k}" title="share of the total variance explained by this '
            f'component, and by components 1 to {k + 1}">{100 * share:.2f} % of the variance '
            f"(cumulative {100 * cumulative:.2f} %)</span>\n"
            f"</div>"
        )
    return "\n".join(rows)


def explorer_page(document, *, triangles, trajectories, rate_hz=None, title=None) -> str:
    """The explorer page of one model, as a string of HTML.

    Parameters
    ----------
    document : dict
        The model file as read by :func:`json.load` (format ``gnome-model`` version 1); it is
        embedded unchanged.
    triangles : array_like of int, shape (n_triangles, 3)
        The mesh over the markers, e.g. :func:`gnome.mesh.model_triangles` of the model; may be empty.
    trajectories : sequence of (str, array_like of int (n_frames,), array_like (n_frames, n_components))
        ``(utterance, frame numbers, scores)`` of each utterance the play button can animate,
        scores as :meth:`gnome.Model.transform` gives them.
    rate_hz : float or None
        Frames per second of playback; None plays at :data:`PLAYBACK_RATE_HZ` and says that the
        capture rate is unknown.
    title : str or None
        Page title; default: ``"{model}: explorer"`` with the file's model id.

    Returns
    -------
    str
        A self-contained HTML page: the same arguments give the same text.
    """
    model = Model.from_dict(document, source="explorer_page: document")
    n_dims = model.n_dims_
    if n_dims not in (2, 3) or model.n_vars_ % n_dims:
        raise ValueError(
            f"explorer_page: document has {model.n_vars_} columns and n_dims {n_dims}; "
            "the explorer draws 3-D markers or 2-D midsagittal ones"
        )
    n_markers = model.n_vars_ // n_dims
    markers = document.get("markers") or [f"m{i + 1}" for i in range(n_markers)]
    if len(markers) != n_markers:
        raise ValueError(f"explorer_page: document names {len(markers)} markers for {n_markers} markers of data")
    triangles = as_triangles(triangles, "explorer_page", n_markers)
    checked = _check_trajectories(trajectories, len(model.directions_))
    playback_known = rate_hz is not None
    if playback_known:
        try:
            rate_hz = float(rate_hz)
        except (TypeError, ValueError):
            raise ValueError(f"explorer_page: rate_hz must be a number of frames per second, got {rate_hz!r}") from None
        if not math.isfinite(rate_hz) or rate_hz <= 0:
            raise ValueError(f"explorer_page: rate_hz must be a positive number of frames per second, got {rate_hz!r}")
    else:
        rate_hz = PLAYBACK_RATE_HZ
    name = str(document.get("model") or "model")
    title = str(title) if title is not None else f"{name}: explorer"

    if n_dims == 3:
        labels = AXIS_LABELS_3D
        panels = [
            {"id": "frontal", "title": FRONTAL_TITLE, "axes": [0, 2]},
            {"id": "profile", "title": PROFILE_TITLE, "axes": [1, 2]},
        ]
    else:
        labels = AXIS_LABELS_2D
        panels = [{"id": "midsagittal", "title": MIDSAGITTAL_TITLE, "axes": [0, 1]}]
    for panel in panels:
        # What each drawn axis is, in anatomical directions: horizontal first, then vertical.
        panel["labels"] = [labels[axis] for axis in panel["axes"]]
    view = {
        "bounds": _bounds(model, checked, n_markers, n_dims),
        "panels": panels,
        "rate_hz": rate_hz,
        "rate_known": playback_known,
        "markers": [str(m) for m in markers],
    }
    guide_set = document.get("guide_set")
    degree = model.degree_
    summary = (
        f"{html.escape(name)}: {len(model.directions_)} components, "
        f"{'linear' if degree == 1 else f'polynomial of degree {degree}'}, "
        f"{'guide set ' + html.escape(repr(str(guide_set))) if guide_set else 'plain (unguided)'}; "
        f"{n_markers} markers in {n_dims}-D, fitted on {model.n_frames_} frames. "
        f"Playback at {rate_hz:g} frames/s"
        f"{'' if playback_known else ' (the capture rate is not recorded)'}."
    )
    utterances = "\n".join(
        f'<option value="{i}">{html.escape(t["name"])} ({len(t["frame"])} frames)</option>'
        for i, t in enumerate(checked)
    )
    filled = {
        "TITLE": html.escape(title),
        "SUMMARY": summary,
        "CONTROLS": _controls(document),
        "UTTERANCES": utterances,
        "MODEL": _json_for_script(document),
        "MESH": _json_for_script({"triangles": triangles.tolist()}),
        "TRAJECTORIES": _json_for_script(checked),
        "VIEW": _json_for_script(view),
    }
    # One pass over the template, so text filled in is never searched for placeholders.
    pieces = _template().split("@@")
    names = pieces[1::2]
    if len(pieces) % 2 != 1 or set(names) != set(_SLOTS):
        raise RuntimeError(f"explorer template: placeholders {sorted(set(names))} are not {sorted(_SLOTS)}")
    return "".join(filled[piece] if i % 2 else piece for i, piece in enumerate(pieces))


def trajectories_from_frames(model: Model, coords, utterance, frame, *, max_frames: int = DEFAULT_MAX_FRAMES):
    """Encoded score trajectories of the utterances of a frames file.

    Parameters
    ----------
    model : Model
        A fitted model of the frames' markers.
    coords : ndarray, shape (n_frames, n_markers, n_dims)
    utterance : ndarray of str, shape (n_frames,)
    frame : ndarray of int, shape (n_frames,)
        Frame number within the utterance; each utterance's frames are ordered by it.
    max_frames : int
        Whole utterances are taken in the order they first appear until the next one would
        bring the total above ``max_frames`` (the first utterance is always taken).

    Returns
    -------
    list of (str, ndarray of int (n,), ndarray (n, n_components))
        ``(utterance, frame numbers, model.transform of its frames)``.
    """
    coords = np.asarray(coords, dtype=np.float64)
    utterance = np.asarray(utterance).astype(str)
    frame = np.asarray(frame)
    if coords.ndim != 3:
        raise ValueError(f"trajectories_from_frames: coords must have shape (n_frames, n_markers, n_dims), got {coords.shape}")
    if utterance.shape != (coords.shape[0],) or frame.shape != (coords.shape[0],):
        raise ValueError(
            f"trajectories_from_frames: utterance and frame must have shape ({coords.shape[0]},), "
            f"got {utterance.shape} and {frame.shape}"
        )
    if isinstance(max_frames, bool) or not isinstance(max_frames, (int, np.integer)) or max_frames < 1:
        raise ValueError(f"trajectories_from_frames: max_frames must be a positive integer, got {max_frames!r}")
    chosen, total = [], 0
    for name in dict.fromkeys(utterance.tolist()):
        rows = np.flatnonzero(utterance == name)
        if chosen and total + rows.size > max_frames:
            break
        chosen.append((name, rows[np.argsort(frame[rows], kind="stable")]))
        total += rows.size
    flat = coords.reshape(coords.shape[0], -1)
    return [(name, frame[rows].astype(np.int64), model.transform(flat[rows])) for name, rows in chosen]


def build_explorer(model_path, frames, *, max_frames: int = DEFAULT_MAX_FRAMES, mesh=None) -> str:
    """The explorer page of the model file ``model_path`` with trajectories from ``frames``.

    ``frames`` is a :class:`gnome.frames.Frames` (the data the model
    was fitted on, or other frames of its markers in its head frame); its ``rate_hz``, when it
    has one, sets the playback rate. The mesh is ``mesh`` (triangles by marker names, or a
    triangle file, as :func:`gnome.mesh.mesh_triangles` takes them) or, by default,
    :func:`gnome.mesh.face_mesh` of the neutral face (every score zero) in the frontal view,
    or in the plane of 2-D data: :func:`gnome.mesh.model_triangles`, as in Figure 3 and the
    animations.
    """
    with open(model_path, encoding="utf-8") as stream:
        try:
            document = json.load(stream)
        except json.JSONDecodeError as error:
            raise ValueError(f"{model_path}: not valid JSON ({error})") from None
    model = Model.from_dict(document, source=str(model_path))
    markers = frames.markers.tolist()
    if document.get("markers") is not None and markers != document["markers"]:
        raise ValueError(
            f"{model_path}: the model's markers {document['markers']} are not those of the frames ({markers})"
        )
    # The mesh of Figure 3 and the animations: the same markers, the same neutral face.
    triangles = model_triangles(model, mesh, markers=markers)
    trajectories = trajectories_from_frames(
        model, frames.coords, frames.utterance, frames.frame, max_frames=max_frames
    )
    return explorer_page(document, triangles=triangles, trajectories=trajectories, rate_hz=frames.rate_hz)
