"""The guide designer: one self-contained HTML page per session to design a guide set by eye.

In the paper the guide set was found step by step (Section 3.2): look at the plain first
component of the residual moved from its minimum to its maximum score, name the articulatory
movement it shows, choose the markers that represent it, remove that guide's component and go
on. The page (:func:`designer_page`) embeds the aligned frames, the face mesh and the config's
guide sets, and runs the procedure of :class:`gnome.Model` in JavaScript on float64 arrays:

* the data are centred by their mean over frames, ``X0 = X - mean``, the residual ``R = X0``;
* a component with guide columns ``G`` has the direction ``d``, the unit eigenvector of the
  largest eigenvalue of ``R[:, G]^T R[:, G]`` (Householder tridiagonalisation as EISPACK's
  tred2, its eigenvalues by implicit QL as tql2, the vector by inverse iteration as LAPACK's
  dstein), its largest entry made positive; the score is ``s = R[:, G] @ d``;
* the basis is ``[1, z, ..., z**degree]`` of ``z = (s - mean(s)) / std(s)`` (population
  standard deviation), orthonormalised by classical Gram-Schmidt twice (``P = T^T Q``); the
  coefficients are ``T^-1 (Q R)`` and the residual becomes ``R - Q^T (Q R)``;
* variance explained is ``1 - |R_k|^2 / |X0|^2``, relative variance the share of the remaining
  variance a component takes, mean marker error the mean over frames and markers of the
  Euclidean norm of a marker's residual: the measures of :func:`gnome.evaluate.model_metrics`.

So the page's components, scores and measures equal ``gnome.Model``'s on the same guide set to
rounding (tests/browser/test_designer.py checks 1e-9). The plain component shown at each step
is the component of all columns; plain PCA (``Model(k, degree=1)``) is the comparison in the
running table. Every component of a design has one degree, as every component of a
:class:`gnome.Model` has: changing the degree refits the accepted steps.

The page exports the design as YAML to paste under ``guide_sets:`` in a config (the schema's
``name``, ``markers`` and ``axes``, with the ``models:`` entry giving its degree as a comment)
and a JSON record of the session (format ``gnome-designer-session`` version 1: each step's
plain component, the guide chosen and what it explained; read back for the audit by
:mod:`gnome.design_record`). Above :data:`MAX_VALUES` values
(frames x coordinates) or :data:`MAX_COORDINATES` coordinates the page embeds no data and shows
how to design with the Python API instead, so a dense mesh never freezes a browser.

For tests and scripting the page exposes ``window.gnomeDesigner`` (``state()``, ``scores(k)``,
``layout()``, ``pause()``, ``setPhase(f)``, ``exportYaml()``, ``exportSession()``; see
docs/designer.md). The HTML and the styles live in the package data file
``designer_template.html``, the numerical procedure in ``designer_engine.js`` and the controls
and drawing in ``designer.js``; the page inlines all three.
"""

from __future__ import annotations

import base64
import html
import json
from collections.abc import Mapping, Sequence
from importlib import resources

import numpy as np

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
    mesh_triangles,
)
from .model import MAX_DEGREE, guide_axis_letters, guide_columns

__all__ = [
    "DEFAULT_DEGREE",
    "DEFAULT_GUIDE_SET_NAME",
    "MAX_COORDINATES",
    "MAX_VALUES",
    "build_designer",
    "designer_page",
]

#: Above this many values (frames x coordinates) the page embeds no data: the design needs the
#: Python API. At the limit a page holds about 43 MB of data and a step takes up to a second.
MAX_VALUES = 4_000_000
#: Above this many coordinates (markers x dimensions) likewise: each step takes an eigenvector of
#: the residual's coordinates x coordinates covariance, which grows with their cube.
MAX_COORDINATES = 300
#: The degree a design starts with (cubic, as gnoME's non-linear models).
DEFAULT_DEGREE = 3
#: The name the exported guide set starts with.
DEFAULT_GUIDE_SET_NAME = "designed"
#: Share of each axis' span added on both sides of the drawn area.
_PAD = 0.08
#: The placeholders of the template, ``@@NAME@@``, each occurring at least once.
_SLOTS = ("TITLE", "SUMMARY", "LIMIT", "VIEW", "DATA", "ENGINE", "SCRIPT")


def _asset(name: str) -> str:
    return resources.files("gnome").joinpath(name).read_text(encoding="utf-8")


def _json_for_script(value) -> str:
    """``value`` as compact JSON that can sit inside a ``<script>`` element unchanged.

    ``<``, ``>`` and ``&`` only occur inside JSON strings, where their ``\\u`` escapes mean the
    same, so ``JSON.parse`` gives back exactly ``value``; every character beyond ASCII is a
    ``\\u`` escape too (U+2028 and U+2029 among them). The page puts the names it reads from
    them into the page only through ``textContent`` and ``value``.
    """
    text = json.dumps(value, separators=(",", ":"), ensure_ascii=True, allow_nan=False)
    return text.replace("<", "\\u003c").replace(">", "\\u003e").replace("&", "\\u0026")


def _check_coords(coords, markers):
    coords = np.asarray(coords)
    if coords.ndim != 3 or coords.shape[2] not in (2, 3):
        raise ValueError(
            f"designer_page: coords must have shape (n_frames, n_markers, 3) or (n_frames, n_markers, 2), "
            f"got {coords.shape}"
        )
    if not np.issubdtype(coords.dtype, np.number) or np.issubdtype(coords.dtype, np.complexfloating):
        raise ValueError(f"designer_page: coords must be real numbers, got dtype {coords.dtype}")
    coords = coords.astype(np.float64, copy=False)
    if isinstance(markers, (str, bytes)):
        raise ValueError(f"designer_page: markers must be a list of marker names, got {markers!r:.80}")
    markers = [str(m) for m in markers]
    if len(markers) != coords.shape[1]:
        raise ValueError(f"designer_page: {len(markers)} marker names for {coords.shape[1]} markers of data")
    repeated = sorted({m for m in markers if markers.count(m) > 1})
    if repeated:
        raise ValueError(f"designer_page: marker names repeat: {repeated}")
    if coords.shape[0] < 2:
        raise ValueError(f"designer_page: coords has {coords.shape[0]} frames; a design needs at least 2")
    if not np.all(np.isfinite(coords)):
        frame = int(np.flatnonzero(~np.all(np.isfinite(coords.reshape(len(coords), -1)), axis=1))[0])
        raise ValueError(f"designer_page: coords holds NaN or infinite values (first in frame {frame})")
    flat = coords.reshape(len(coords), -1)
    if not np.any(flat != flat[0]):
        raise ValueError("designer_page: coords has no variance: every frame is the same")
    return coords, markers


def _check_degree(degree):
    if isinstance(degree, bool) or not isinstance(degree, (int, np.integer)) or not 1 <= degree <= MAX_DEGREE:
        raise ValueError(f"designer_page: degree must be an integer from 1 to {MAX_DEGREE}, got {degree!r}")
    return int(degree)


def _check_limit(value, name):
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise ValueError(f"designer_page: {name} must be a positive integer, got {value!r}")
    return int(value)


def _guide_set_options(guide_sets, markers, n_dims):
    """The config's guide sets as the page replays them, each checked against the data's markers.

    A guide set naming a marker the frames do not hold (cleaning dropped it) is listed but
    cannot be replayed; ``problem`` says why.
    """
    if guide_sets is None:
        return []
    if not isinstance(guide_sets, Mapping):
        raise ValueError(f"designer_page: guide_sets must map guide set names to lists of components, got {guide_sets!r:.80}")
    options = []
    for set_name, components in guide_sets.items():
        where = f"designer_page: guide set {str(set_name)!r}"
        if isinstance(components, (str, bytes, Mapping)) or not isinstance(components, Sequence) or not components:
            raise ValueError(f"{where}: must be a non-empty list of components, got {components!r:.80}")
        listed, problem = [], None
        for position, component in enumerate(components):
            if not isinstance(component, Mapping) or "name" not in component or "markers" not in component:
                raise ValueError(f"{where}, component {position + 1}: must have a name and markers, got {component!r:.80}")
            guide_markers = component["markers"]
            if isinstance(guide_markers, (str, bytes)) or not isinstance(guide_markers, Sequence):
                raise ValueError(f"{where}, component {str(component['name'])!r}: markers must be a list of names")
            axes = component.get("axes")
            if axes is not None and not isinstance(axes, str):
                raise ValueError(f"{where}, component {str(component['name'])!r}: axes must be letters such as 'yz'")
            entry = {
                "name": str(component["name"]),
                "markers": [str(m) for m in guide_markers],
                "axes": axes or guide_axis_letters(n_dims),
            }
            if problem is None:
                try:
                    guide_columns(
                        markers, entry["markers"], axes, n_dims=n_dims, context=f"component {entry['name']!r}"
                    )
                except ValueError as error:
                    problem = str(error)
            listed.append(entry)
        options.append({"name": str(set_name), "components": listed, "problem": problem})
    return options


def _python_snippet(markers, options, degree, n_dims):
    """How to fit a guided model of these frames with the Python API, as code."""
    usable = next((o for o in options if o["problem"] is None), None)
    if usable is not None:
        components = usable["components"]
    else:
        components = [{"name": "first", "markers": markers[: min(3, len(markers))], "axes": None}]
    guides = ",\n".join(
        f"    guide_columns(markers, {c['markers']!r}"
        + (f", {c['axes']!r}" if c.get("axes") and c["axes"] != guide_axis_letters(n_dims) else "")
        + ", n_dims=n_dims)"
        for c in components
    )
    names = [c["name"] for c in components]
    return (
        "from gnome import Model\n"
        "from gnome.frames import Frames\n"
        "from gnome.model import guide_columns\n\n"
        'frames = Frames.load("results/aligned/frames.npz")\n'
        "coords, markers = frames.coords, frames.markers.tolist()\n"
        "n_frames, n_markers, n_dims = coords.shape\n"
        "X = coords.reshape(n_frames, -1)\n"
        f"guides = [\n{guides},\n]\n"
        f"model = Model(len(guides), degree={degree}, guides=guides,\n"
        f"              component_names={names!r})\n"
        "model.fit(X)\n"
        "print(model.variance_explained_)  # after 1, 2, ... components\n"
        "# The next step: the plain first component of what remains.\n"
        "residual = X - model.inverse_transform(model.transform(X))\n"
        "plain = Model(1, degree=model.degree).fit(residual)\n"
    )


def _limit_section(n_frames, n_vars, max_values, max_coordinates, snippet):
    what = []
    if n_frames * n_vars > max_values:
        what.append(f"{n_frames} frames x {n_vars} coordinates = {n_frames * n_vars} values (the page's limit: {max_values})")
    if n_vars > max_coordinates:
        what.append(f"{n_vars} coordinates (the page's limit: {max_coordinates})")
    return (
        '<section id="limit">\n<h2>This session is too large to design in the browser</h2>\n'
        f"<p>It has {html.escape('; and '.join(what))}: each step would take many seconds and "
        "the page would hold the data many times over, so it holds none. Design the guide set with the "
        "Python API instead: <code>gnome.Model</code> with <code>guides=</code> fits the same components, "
        "and a plain <code>Model(1)</code> of the residual shows the next one (docs/designer.md).</p>\n"
        f"<pre><code>{html.escape(snippet)}</code></pre>\n</section>"
    )


def designer_page(
    coords,
    markers,
    *,
    triangles,
    guide_sets=None,
    degree: int = DEFAULT_DEGREE,
    max_values: int = MAX_VALUES,
    max_coordinates: int = MAX_COORDINATES,
    title=None,
) -> str:
    """The guide designer page of a session, as a string of HTML.

    Parameters
    ----------
    coords : array_like, shape (n_frames, n_markers, 3) or (n_frames, n_markers, 2)
        The aligned frames (mm), as the models are fitted on them; 2-D data are midsagittal
        (anterior, vertical).
    markers : sequence of str, n_markers names in column order
    triangles : array_like of int, shape (n_triangles, 3)
        The mesh over the markers (:func:`gnome.mesh.mesh_triangles`); may be empty.
    guide_sets : mapping of str to list of dict, or None
        The config's ``guide_sets`` (components with ``name``, ``markers``, optional ``axes``),
        offered for replay; one naming a marker the data lack is listed as not replayable.
    degree : int
        The degree the design starts with, 1 to 5.
    max_values, max_coordinates : int
        Above ``n_frames * n_vars > max_values`` or ``n_vars > max_coordinates`` the page holds
        no data and shows how to design with the Python API.
    title : str or None
        Page title; default ``"Guide designer"``.

    Returns
    -------
    str
        A self-contained HTML page (no network, no server): the same arguments give the same text.
    """
    coords, markers = _check_coords(coords, markers)
    degree = _check_degree(degree)
    max_values = _check_limit(max_values, "max_values")
    max_coordinates = _check_limit(max_coordinates, "max_coordinates")
    n_frames, n_markers, n_dims = coords.shape
    n_vars = n_markers * n_dims
    triangles = as_triangles(triangles, "designer_page", n_markers)
    options = _guide_set_options(guide_sets, markers, n_dims)
    title = "Guide designer" if title is None else str(title)
    limited = n_frames * n_vars > max_values or n_vars > max_coordinates

    if n_dims == 3:
        labels = AXIS_LABELS_3D
        panels = [
            {"id": "frontal", "title": FRONTAL_TITLE, "axes": list(FRONTAL)},
            {"id": "profile", "title": PROFILE_TITLE, "axes": list(PROFILE)},
        ]
    else:
        labels = AXIS_LABELS_2D
        panels = [{"id": "midsagittal", "title": MIDSAGITTAL_TITLE, "axes": list(MIDSAGITTAL)}]
    for panel in panels:
        panel["labels"] = [labels[axis] for axis in panel["axes"]]
    low, high = coords.min(axis=(0, 1)), coords.max(axis=(0, 1))
    pad = _PAD * np.maximum(high - low, 1.0)
    view = {
        "markers": markers,
        "n_frames": n_frames,
        "n_dims": n_dims,
        "axis_letters": guide_axis_letters(n_dims),
        "degree": degree,
        "max_degree": MAX_DEGREE,
        "guide_set_name": DEFAULT_GUIDE_SET_NAME,
        "guide_sets": options,
        "triangles": triangles.tolist(),
        "bounds": [[float(a), float(b)] for a, b in zip(low - pad, high + pad)],
        "panels": panels,
        "limits": {"max_values": max_values, "max_coordinates": max_coordinates},
        "limited": bool(limited),
    }
    # The frames as float64 little-endian bytes: every value exactly, a third of JSON's size.
    data = None if limited else base64.b64encode(coords.reshape(n_frames, n_vars).astype("<f8").tobytes()).decode("ascii")
    summary = (
        f"{n_frames} frames of {n_markers} markers in {n_dims}-D ({n_vars} coordinates); "
        f"{len(options)} guide set{'' if len(options) == 1 else 's'} of the configuration to replay."
    )
    scripts = {name: _asset(name) for name in ("designer_engine.js", "designer.js")}
    for name, script in scripts.items():
        if "</script" in script.lower() or "<!--" in script:
            raise RuntimeError(f"{name}: holds '</script' or '<!--', which would end its <script> element")
    filled = {
        "TITLE": html.escape(title),
        "SUMMARY": html.escape(summary),
        "LIMIT": _limit_section(n_frames, n_vars, max_values, max_coordinates, _python_snippet(markers, options, degree, n_dims))
        if limited
        else "",
        "VIEW": _json_for_script(view),
        "DATA": _json_for_script(data),
        "ENGINE": scripts["designer_engine.js"],
        "SCRIPT": scripts["designer.js"],
    }
    # One pass over the template, so text filled in is never searched for placeholders.
    pieces = _asset("designer_template.html").split("@@")
    names = pieces[1::2]
    if len(pieces) % 2 != 1 or set(names) != set(_SLOTS):
        raise RuntimeError(f"designer template: placeholders {sorted(set(names))} are not {sorted(_SLOTS)}")
    return "".join(filled[piece] if i % 2 else piece for i, piece in enumerate(pieces))


def build_designer(
    frames,
    *,
    guide_sets=None,
    mesh=None,
    degree: int = DEFAULT_DEGREE,
    max_values: int = MAX_VALUES,
    max_coordinates: int = MAX_COORDINATES,
) -> str:
    """The guide designer page of a frames file (:class:`gnome.frames.Frames`).

    The mesh is ``mesh`` (triangles by marker names, or a triangle file, as
    :func:`gnome.mesh.mesh_triangles` takes them) or, by default, the triangulation of the mean
    face over the frames in the frontal view (the plane of 2-D data).
    """
    coords, markers = _check_coords(frames.coords, frames.markers.tolist())
    triangles = mesh_triangles(markers, coords.mean(axis=0), mesh)
    return designer_page(
        coords,
        markers,
        triangles=triangles,
        guide_sets=guide_sets,
        degree=degree,
        max_values=max_values,
        max_coordinates=max_coordinates,
    )
