"""Guides that choose themselves: the order of guided components, and candidate guide markers.

A guided model (:class:`gnome.Model`) needs, for each component, the markers that
represent one articulator, and an order in which the components are found.  The
study fixes both by hand (config ``guide_sets``).  This module derives them from
the data instead.

:func:`order_guides`
    Orders a pool of candidate marker groups by the rule the guided models are
    built with: at each step, the candidate whose component explains most of the
    then remaining variance comes next (each candidate at most once).
:func:`suggest_guides`
    Suggests guide markers without a pool: by QR factorization with column
    pivoting of per-marker movement (the selection of linearly independent face
    markers of Lucero and Munhall, 2008), or by the largest loadings on the first
    principal direction of the residual, found one group at a time.

Both work on aligned coordinates, shape (n_frames, n_markers, n_dims), whose
columns are ``marker * n_dims + axis`` as in :mod:`gnome.model`.  Axis letters
of candidates name anatomical directions (:func:`gnome.model.guide_columns`):
x lateral, y anterior, z vertical; 2-D (midsagittal) data have y and z only.

References: Lucero, J. C. and Munhall, K. G. (2008), "Analysis of facial motion
patterns during speech using a matrix factorization algorithm", J. Acoust. Soc.
Am. 124(4), 2283-2290; Golub, G. H. and Van Loan, C. F., *Matrix Computations*,
section 5.4 (QR with column pivoting).
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd
import scipy.linalg
import yaml

from .model import MAX_DEGREE, Model, guide_columns

__all__ = [
    "ORDER_COLUMNS",
    "SHARE_COLUMNS",
    "SUGGESTION_COLUMNS",
    "SUGGEST_METHODS",
    "candidate_pool",
    "candidate_shares",
    "guide_set_from_order",
    "order_guides",
    "suggest_guides",
    "suggestion_to_yaml",
]

#: Columns of the first table of :func:`order_guides`.
ORDER_COLUMNS = ("step", "chosen", "explained", "cumulative", "runner_up", "margin")
#: Columns of the second (long) table of :func:`order_guides`.
SHARE_COLUMNS = ("step", "candidate", "explained", "selected")
#: Methods of :func:`suggest_guides`.
SUGGEST_METHODS = ("qr", "loadings")
#: Columns of the table of :func:`suggest_guides`.
SUGGESTION_COLUMNS = ("rank", "markers", "score", "explained")

#: Shares within this of the best count as tied; the first in candidate order wins.
TIE_TOLERANCE = 1e-12
#: A candidate whose guide columns keep less than this share of the data's sum of
#: squares has nothing left to guide a component and cannot be chosen.
NO_VARIANCE_SHARE = 1e-12


# ---------------------------------------------------------------------- checks
def _check_coords(coords, markers, *, min_frames=3):
    """``coords`` as float64 (n_frames, n_markers, n_dims) and the marker names as a list."""
    coords = np.asarray(coords, dtype=np.float64)
    if coords.ndim != 3:
        raise ValueError(f"coords must have shape (n_frames, n_markers, n_dims), got {coords.shape}")
    markers = [str(m) for m in markers]
    if len(markers) != coords.shape[1]:
        raise ValueError(f"markers names {len(markers)} markers but coords has {coords.shape[1]}")
    repeated = sorted({m for m in markers if markers.count(m) > 1})
    if repeated:
        raise ValueError(f"markers repeat: {', '.join(repeated)}")
    if coords.shape[0] < min_frames:
        raise ValueError(f"coords has {coords.shape[0]} frames, at least {min_frames} are needed")
    if not np.all(np.isfinite(coords)):
        frame = int(np.flatnonzero(~np.all(np.isfinite(coords), axis=(1, 2)))[0])
        raise ValueError(f"coords holds NaN or inf (first in frame {frame}); clean and align the data first")
    return coords, markers


def _check_count(value, name):
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise ValueError(f"{name} must be a positive integer, got {value!r}")
    return int(value)


def candidate_pool(candidates, markers, *, n_dims=3, label="candidate"):
    """The pool as a list of (name, marker list, axes or None, guide columns), in the given order.

    A candidate is ``{"markers": [...], "axes": "yz"}`` (axes optional) or, for
    short, a list of marker names.  Messages name a candidate as
    ``f"{label} {name!r}"``, e.g. ``label="config guide_candidates, candidate"``.
    """
    if not isinstance(candidates, Mapping) or not candidates:
        raise ValueError(
            f"candidates must be a non-empty dict of name -> {{markers: [...], axes: optional str}}, got {candidates!r}"
        )
    pool = []
    for name, spec in candidates.items():
        context = f"{label} {name!r}"
        if isinstance(spec, Mapping):
            unknown = sorted(set(spec) - {"markers", "axes", "name"})
            if unknown:
                raise ValueError(f"{context}: unknown keys {unknown} (a candidate has markers and optionally axes)")
            group, axes = spec.get("markers"), spec.get("axes")
        elif isinstance(spec, Sequence) and not isinstance(spec, str):
            group, axes = spec, None
        else:
            raise ValueError(
                f"{context}: must be {{markers: [...], axes: optional str}} or a list of markers, got {spec!r}"
            )
        if isinstance(group, str) or not isinstance(group, Sequence):
            raise ValueError(f"{context}: markers must be a list of marker names, got {group!r}")
        if axes is not None and not isinstance(axes, str):
            raise ValueError(f"{context}: axes must be a string of axis letters such as 'yz', got {axes!r}")
        columns = guide_columns(markers, list(group), axes, n_dims=n_dims, context=context)
        pool.append((str(name), [str(m) for m in group], axes, columns))
    return pool


# ---------------------------------------------------------------------- ordering
def _component_on(residual, columns, *, degree, name):
    """One guided component fitted on ``residual``: (model, share of the residual it explains)."""
    model = Model(1, degree=degree, guides=[columns], component_names=[name]).fit(residual)
    return model, float(model.variance_explained_[0])


def candidate_shares(residual, pool, *, degree, total):
    """The component each candidate of ``pool`` would guide on ``residual``, and its share.

    residual : ndarray, shape (n_frames, n_vars), the data left by the components before
    pool : list of (name, markers, axes, guide columns), as :func:`candidate_pool` gives it
    degree : int, the degree of each component's regression
    total : float, the sum of squares of the centred data: a candidate whose guide
        columns keep no more than ``NO_VARIANCE_SHARE`` of it has nothing left to guide

    Returns a list, in pool order, of (one-component :class:`gnome.Model` fitted on
    ``residual``, share of ``residual``'s sum of squares it explains), or (None, NaN)
    for a candidate without variance left.
    """
    fitted = []
    for name, _, _, columns in pool:
        guide = residual[:, columns]
        if float(np.einsum("ij,ij->", guide, guide)) <= NO_VARIANCE_SHARE * total:
            fitted.append((None, float("nan")))
        else:
            fitted.append(_component_on(residual, columns, degree=int(degree), name=name))
    return fitted


def _subtract(residual, model):
    """What the component leaves of ``residual``: ``residual - reconstruction``."""
    return residual - model.inverse_transform(model.transform(residual))


def order_guides(coords, markers, candidates, *, n_components, degree=1):
    """Order candidate guides by the variance their components explain, one step at a time.

    The rule by which the guided models add components: at step k every
    candidate not yet chosen gives the component it would guide on the current
    residual R (first principal direction of ``R[:, guide]``, its score, the
    least-squares degree-``degree`` polynomial regression of every column of R on
    that score: a one-component :class:`gnome.Model` fitted on R); the chosen
    candidate is the one whose component explains the largest share of R's sum
    of squares.  Its prediction is subtracted and the next step starts.  A
    candidate is chosen at most once.  Shares within ``TIE_TOLERANCE`` of the best
    are tied and the first in candidate order wins, so the result is fully
    determined by the inputs.

    The chosen order fitted with :class:`gnome.Model` (through
    :func:`guide_set_from_order` and :func:`gnome.specs.fit_study_model`) gives
    the same components, so ``cumulative`` equals that model's
    ``variance_explained_``.

    Parameters
    ----------
    coords : ndarray, shape (n_frames, n_markers, n_dims)
        Aligned coordinates, every value finite.
    markers : sequence of str, the marker names of ``coords``.
    candidates : dict of str -> {"markers": [...], "axes": optional str}
        The pool: each candidate is a marker group (and optionally axes, such as
        ``"y"``) that may guide one component.  A list of markers stands for
        ``{"markers": list}``.  Dict order is the tie-break order.
    n_components : int, steps to take, at most the number of candidates.
    degree : int, 1 to 5, the degree of each component's regression.

    Returns
    -------
    order : DataFrame, one row per step
        ``step`` (1-based), ``chosen`` (candidate name), ``explained`` (share of
        the then remaining sum of squares its component explains), ``cumulative``
        (``1 - |R_k|^2 / |X0|^2`` after the step), ``runner_up`` (the best of the
        others, None at the last candidate) and ``margin`` (chosen minus runner-up share).
    shares : DataFrame, long format
        ``step``, ``candidate``, ``explained``, ``selected`` (bool): the share every
        candidate still in the pool would explain at every step (NaN for a
        candidate whose guide columns have no variance left: it cannot be chosen).
    """
    coords, markers = _check_coords(coords, markers)
    n_frames, _, n_dims = coords.shape
    pool = candidate_pool(candidates, markers, n_dims=n_dims)
    n_components = _check_count(n_components, "n_components")
    if isinstance(degree, bool) or not isinstance(degree, (int, np.integer)) or not 1 <= degree <= MAX_DEGREE:
        raise ValueError(f"degree must be an integer from 1 to {MAX_DEGREE}, got {degree!r}")
    if n_components > len(pool):
        raise ValueError(
            f"n_components={n_components} but candidates holds only {len(pool)} "
            f"({', '.join(name for name, *_ in pool)}), and each is chosen at most once"
        )
    if n_frames < degree + 2:
        raise ValueError(f"coords has {n_frames} frames; a degree-{degree} component needs at least {degree + 2}")
    X = coords.reshape(n_frames, -1)
    residual = X - X.mean(axis=0)
    total = float(np.einsum("ij,ij->", residual, residual))
    if total <= 0.0:
        raise ValueError("coords has no variance: every frame is the same")
    left = list(range(len(pool)))
    steps, shares = [], []
    for step in range(1, n_components + 1):
        fitted = dict(zip(left, candidate_shares(residual, [pool[i] for i in left], degree=degree, total=total)))
        eligible = [i for i in left if np.isfinite(fitted[i][1])]
        if not eligible:
            raise ValueError(
                f"step {step}: no candidate left ({', '.join(pool[i][0] for i in left)}) has variance in its "
                "guide columns: they are explained by the candidates chosen before"
            )
        best_share = max(fitted[i][1] for i in eligible)
        chosen = next(i for i in eligible if fitted[i][1] >= best_share - TIE_TOLERANCE)
        others = [i for i in eligible if i != chosen]
        runner_up = max(others, key=lambda i: fitted[i][1]) if others else None
        model, share = fitted[chosen]
        residual = _subtract(residual, model)
        after = float(np.einsum("ij,ij->", residual, residual))
        steps.append(
            {
                "step": step,
                "chosen": pool[chosen][0],
                "explained": share,
                "cumulative": 1.0 - after / total,
                "runner_up": None if runner_up is None else pool[runner_up][0],
                "margin": float("nan") if runner_up is None else share - fitted[runner_up][1],
            }
        )
        for index in left:
            shares.append(
                {"step": step, "candidate": pool[index][0], "explained": fitted[index][1], "selected": index == chosen}
            )
        left.remove(chosen)
    return pd.DataFrame(steps, columns=list(ORDER_COLUMNS)), pd.DataFrame(shares, columns=list(SHARE_COLUMNS))


def guide_set_from_order(order, candidates):
    """The guide set, in the chosen order, as config ``guide_sets`` and :func:`gnome.specs.fit_study_model` take it.

    order : the first table of :func:`order_guides` (its ``chosen`` column, by
        ``step``), or a sequence of candidate names.
    candidates : the pool given to :func:`order_guides`.

    Returns a list of ``{"name", "markers"}`` dicts, with ``"axes"`` where the
    candidate has axes.
    """
    if isinstance(order, pd.DataFrame):
        if "chosen" not in order.columns:
            raise ValueError(
                f"order must be the table of order_guides with a 'chosen' column, got columns {list(order.columns)}"
            )
        names = list(order.sort_values("step")["chosen"]) if "step" in order.columns else list(order["chosen"])
    elif isinstance(order, Sequence) and not isinstance(order, str):
        names = list(order)
    else:
        raise ValueError(f"order must be the table of order_guides or a list of candidate names, got {order!r}")
    if not isinstance(candidates, Mapping):
        raise ValueError(f"candidates must be the dict given to order_guides, got {candidates!r}")
    repeated = sorted({n for n in names if names.count(n) > 1})
    if repeated:
        raise ValueError(f"order names candidates more than once: {', '.join(map(str, repeated))}")
    guide_set = []
    for name in names:
        if name not in candidates:
            raise ValueError(
                f"order chose {name!r}, which is not among the candidates ({', '.join(map(str, candidates))})"
            )
        spec = candidates[name]
        group, axes = (spec.get("markers"), spec.get("axes")) if isinstance(spec, Mapping) else (spec, None)
        component = {"name": str(name), "markers": [str(m) for m in group]}
        if axes is not None:
            component["axes"] = axes
        guide_set.append(component)
    return guide_set


# ---------------------------------------------------------------------- suggestion
def _marker_features(centred, allowed):
    """Each allowed marker's movement along its own first principal direction, shape (n_frames, n_allowed).

    ``centred`` has shape (n_frames, n_markers, n_dims).  The direction is the
    top eigenvector of the marker's n_dims x n_dims covariance; the feature is
    in mm, not standardized.
    """
    features = np.empty((centred.shape[0], len(allowed)))
    for column, index in enumerate(allowed):
        block = centred[:, index, :]
        _, vectors = scipy.linalg.eigh(block.T @ block)
        features[:, column] = block @ vectors[:, -1]
    return features


def _sequential_shares(residual, groups, markers, n_dims):
    """Share of the then remaining variance of a linear component guided by each group, in turn."""
    shares = []
    for group in groups:
        columns = guide_columns(markers, group, n_dims=n_dims, context="suggestion")
        model, share = _component_on(residual, columns, degree=1, name=" ".join(group))
        residual = _subtract(residual, model)
        shares.append(share)
    return shares


def suggest_guides(coords, markers, *, n_groups, method="qr", group_size=1, exclude=()):
    """Suggest guide markers from the data alone, in the order components would take them.

    ``method="qr"`` (one marker per group)
        QR factorization with column pivoting (``scipy.linalg.qr(F,
        pivoting=True)``, LAPACK ``geqp3``) of a matrix F with one column per
        marker; the markers are returned in pivot order.  Column pivoting picks,
        at each step, the column with the largest norm after projecting out the
        columns already picked: the marker whose movement is least linearly
        predictable from the markers chosen before.  Lucero and Munhall (2008)
        selected independent face markers this way.  Pivoting works on single
        columns, so each marker needs one: its movement along its own first
        principal direction (the top eigenvector of its n_dims x n_dims
        covariance), which keeps most of a speech marker's motion because skin
        markers move mostly along one path.  The features stay in mm and are
        not standardized: standardized, a marker that hardly moves (a head
        marker after alignment, pure noise) would look perfectly independent and
        come early; in mm, independence is weighed by how much movement it
        carries.  ``score`` is ``|R_kk| / sqrt(n_frames)``: the RMS movement (mm)
        of the marker that the markers before it do not predict linearly.
    ``method="loadings"``
        One group at a time on the residual R (the centred data at first): the
        first principal direction of all of R's columns (a plain one-component
        :class:`gnome.Model`), the ``group_size`` not yet used markers with the
        largest loadings (norm of the marker's n_dims entries of the unit
        direction), a linear component guided by them, fitted on R and
        subtracted.  ``score`` is the group's squared loading, the share of the
        first direction it carries (0 to 1).

    For both methods ``explained`` is the share of the then remaining variance
    that a linear component guided by the group explains, taking the groups in
    rank order as a guided model would.

    Parameters
    ----------
    coords : ndarray, shape (n_frames, n_markers, n_dims), aligned, finite
    markers : sequence of str, the marker names of ``coords``
    n_groups : int, groups to suggest
    method : ``"qr"`` or ``"loadings"``
    group_size : int, markers per group (``"loadings"`` only; ``"qr"`` takes one)
    exclude : markers never suggested, e.g. the head reference markers

    Returns
    -------
    DataFrame with columns ``rank`` (1-based), ``markers`` (list of names),
    ``score`` and ``explained``; :func:`suggestion_to_yaml` makes it a guide set.
    """
    if method not in SUGGEST_METHODS:
        raise ValueError(f"method must be one of {', '.join(map(repr, SUGGEST_METHODS))}, got {method!r}")
    coords, markers = _check_coords(coords, markers)
    n_frames, _, n_dims = coords.shape
    n_groups = _check_count(n_groups, "n_groups")
    group_size = _check_count(group_size, "group_size")
    if method == "qr" and group_size != 1:
        raise ValueError(
            f"group_size applies to method 'loadings'; method 'qr' suggests one marker per rank, "
            f"got group_size={group_size}"
        )
    exclude = [str(m) for m in (exclude or ())]
    unknown = [m for m in exclude if m not in markers]
    if unknown:
        raise ValueError(f"exclude names markers not in the data: {unknown} (markers are: {', '.join(markers)})")
    allowed = [i for i, m in enumerate(markers) if m not in exclude]
    may_suggest = set(allowed)
    if n_groups * group_size > len(allowed):
        raise ValueError(
            f"n_groups={n_groups} groups of {group_size} marker(s) need {n_groups * group_size} markers, "
            f"but only {len(allowed)} may be suggested"
        )
    centred = coords - coords.mean(axis=0)
    if not np.any(centred[:, allowed, :]):
        raise ValueError("coords has no movement in the markers that may be suggested")
    residual = centred.reshape(n_frames, -1)
    if method == "qr":
        features = _marker_features(centred, allowed)
        triangular, pivots = scipy.linalg.qr(features, mode="r", pivoting=True)
        groups = [[markers[allowed[p]]] for p in pivots[:n_groups]]
        scores = [float(abs(triangular[k, k]) / np.sqrt(n_frames)) for k in range(len(groups))]
        explained = _sequential_shares(residual, groups, markers, n_dims)
    else:
        used, groups, scores, explained = set(), [], [], []
        for _ in range(n_groups):
            direction = Model(1).fit(residual).directions_[0].reshape(-1, n_dims)
            loading = np.linalg.norm(direction, axis=1)
            ranked = [i for i in np.argsort(-loading, kind="stable") if i in may_suggest and markers[i] not in used]
            group = [markers[i] for i in ranked[:group_size]]
            used.update(group)
            columns = guide_columns(markers, group, n_dims=n_dims, context="suggestion")
            model, share = _component_on(residual, columns, degree=1, name=" ".join(group))
            residual = _subtract(residual, model)
            groups.append(group)
            scores.append(float(np.sum(loading[ranked[:group_size]] ** 2)))
            explained.append(share)
    return pd.DataFrame(
        {"rank": np.arange(1, len(groups) + 1), "markers": groups, "score": scores, "explained": explained},
        columns=list(SUGGESTION_COLUMNS),
    )


def _yaml_scalar(text):
    """``text`` as a YAML scalar that reads back as the same string (quoted where needed)."""
    text = str(text)
    plain_safe = text and text.strip() == text and not any(c in text for c in ",[]{}:#&*!|>'\"%@`")
    if plain_safe and yaml.safe_load(text) == text:
        return text
    return json.dumps(text)


def suggestion_to_yaml(table, *, name="suggested", indent=2):
    """A guide set in config syntax from a table of :func:`suggest_guides`, in rank order.

    Each group becomes a component named after its markers (rename them after
    their articulators), with ``axes`` where the table has an ``axes`` column
    with a value.  The snippet is indented by ``indent`` spaces so that it can be
    pasted under ``guide_sets:`` in config.yaml::

          suggested:
            - name: SUB1
              markers: [SUB1]

    It is valid YAML on its own: ``yaml.safe_load`` gives ``{name: [components]}``.
    """
    if not isinstance(table, pd.DataFrame) or "markers" not in table.columns:
        columns = list(table.columns) if isinstance(table, pd.DataFrame) else type(table).__name__
        raise ValueError(f"table must be the DataFrame of suggest_guides with a 'markers' column, got {columns}")
    if len(table) == 0:
        raise ValueError("table has no rows: nothing to write as a guide set")
    if isinstance(indent, bool) or not isinstance(indent, int) or indent < 0:
        raise ValueError(f"indent must be a non-negative integer, got {indent!r}")
    rows = table.sort_values("rank") if "rank" in table.columns else table
    pad = " " * indent
    lines = [f"{pad}{_yaml_scalar(name)}:"]
    for row in rows.itertuples(index=False):
        group = row.markers
        if isinstance(group, str):
            group = [group]
        group = [str(m) for m in group]
        if not group:
            raise ValueError("table has a row without markers")
        lines.append(f"{pad}  - name: {_yaml_scalar(' '.join(group))}")
        lines.append(f"{pad}    markers: [{', '.join(_yaml_scalar(m) for m in group)}]")
        axes = getattr(row, "axes", None)
        if isinstance(axes, str) and axes:
            lines.append(f"{pad}    axes: {_yaml_scalar(axes)}")
    return "\n".join(lines) + "\n"
