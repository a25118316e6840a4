"""The manual guide choice of the paper, made inspectable: one sheet of numbers per step.

Section 3.2 of the paper builds a guided model one component at a time.  At each step
the experimenter synthesized the plain first component of the current residual from
its minimum to its maximum score, looked at it, and picked the articulator, and the
markers that represent it, to guide the next component.  :func:`inspect_guides`
gives, for every step k of a fitted guided model:

* the residual R_k: the data less the model's first k - 1 components
  (:func:`residual_before`);
* the plain first component of R_k: its first principal direction, the score on it
  regressed at the model's degree (a one-component plain :class:`gnome.Model` fitted
  on R_k), the share of R_k's sum of squares it explains, and the marker positions
  it predicts at its minimum and maximum training score, added to the mean shape;
* the share of R_k every candidate guide would explain: the guide set's components
  not used before step k (the one the guide set takes at step k among them) and the
  pool of ``guide_candidates``, each as the one-component guided model that
  :func:`gnome.guides.order_guides` fits for its automatic order
  (:func:`gnome.guides.candidate_shares`).

The share of the guide chosen at step k is the share the model's component k
explains of what components 1 to k - 1 leave (``variance_explained_``, to rounding).

Coordinates have shape (n_frames, n_markers, n_dims) and the model's columns are
``marker * n_dims + axis`` (:mod:`gnome.model`).
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import pandas as pd

from .guides import candidate_pool, candidate_shares
from .model import Model
from .specs import resolve_guide_set

__all__ = [
    "CANDIDATE_COLUMNS",
    "PLAIN",
    "SOURCES",
    "GuideInspection",
    "InspectionStep",
    "inspect_guides",
    "residual_before",
]

#: Columns of :meth:`GuideInspection.table`, one row per step and candidate (and the plain component).
CANDIDATE_COLUMNS = ("step", "name", "source", "markers", "axes", "explained", "explained_of_total", "chosen_by_config")
#: The name and source of the plain component's row.
PLAIN = "plain first component"
#: Where a candidate comes from: the guide set, config ``guide_candidates``, or both (same columns).
SOURCES = ("guide set", "candidates", "guide set and candidates", "plain")


@dataclass(frozen=True)
class InspectionStep:
    """What the experimenter saw at one step of a guided model.

    step : int, 1-based
    chosen : str, the guide the guide set takes at this step
    remaining : float, the share of the data's sum of squares left at this step
        (``|R_k|^2 / |X0|^2``; 1 at step 1)
    plain_share : float, the share of ``|R_k|^2`` the plain first component explains
    direction : ndarray, shape (n_vars,), its unit direction (R_k's first principal direction)
    score_range : (float, float), its minimum and maximum training score (mm along ``direction``)
    low, high : ndarray, shape (n_markers, n_dims): the mean shape plus the plain
        component at its minimum and at its maximum score (mm)
    candidates : DataFrame, one row per candidate in the order given (guide set, then
        pool): ``name``, ``source``, ``markers`` (list), ``axes`` (str or None),
        ``explained`` (share of ``|R_k|^2``, NaN where its guide columns have no
        variance left) and ``chosen_by_config`` (bool)
    """

    step: int
    chosen: str
    remaining: float
    plain_share: float
    direction: np.ndarray
    score_range: tuple[float, float]
    low: np.ndarray
    high: np.ndarray
    candidates: pd.DataFrame


@dataclass(frozen=True)
class GuideInspection:
    """The sheets of one guided model: the mean shape, and one :class:`InspectionStep` per component."""

    guide_set: str | None
    degree: int
    markers: list[str]
    neutral: np.ndarray
    steps: list[InspectionStep]

    def table(self) -> pd.DataFrame:
        """The numbers of every step as one long table (columns :data:`CANDIDATE_COLUMNS`).

        Per step the plain component first (name and source :data:`PLAIN`), then the
        candidates in the order given.  ``markers`` is a JSON list, so names read back
        as written; ``explained_of_total`` is ``explained`` times the step's ``remaining``.
        """
        rows = []
        for step in self.steps:
            rows.append(
                {"step": step.step, "name": PLAIN, "source": "plain", "markers": "[]", "axes": None,
                 "explained": step.plain_share, "explained_of_total": step.plain_share * step.remaining,
                 "chosen_by_config": False}
            )
            for row in step.candidates.itertuples(index=False):
                rows.append(
                    {"step": step.step, "name": row.name, "source": row.source, "markers": json.dumps(row.markers),
                     "axes": row.axes, "explained": row.explained,
                     "explained_of_total": row.explained * step.remaining, "chosen_by_config": row.chosen_by_config}
                )
        return pd.DataFrame(rows, columns=list(CANDIDATE_COLUMNS))


def _check_model(model, coords, markers, where):
    """The fitted guided ``model``, ``coords`` as float64 (n_frames, n_markers, n_dims), the marker names."""
    if not hasattr(model, "mean_"):
        raise ValueError(f"{where}: model is not fitted; fit it or load a model file")
    if model.guides is None:
        raise ValueError(f"{where}: model is a plain model; the guide choice is inspected on a guided model")
    coords = np.asarray(coords, dtype=np.float64)
    if coords.ndim != 3 or coords.shape[2] not in (2, 3):
        raise ValueError(f"{where}: coords must have shape (n_frames, n_markers, 2 or 3), got {coords.shape}")
    markers = [str(m) for m in markers]
    if len(markers) != coords.shape[1]:
        raise ValueError(f"{where}: markers names {len(markers)} markers but coords has {coords.shape[1]}")
    if coords.shape[1] * coords.shape[2] != model.n_vars_:
        raise ValueError(
            f"{where}: coords has {coords.shape[1]} markers x {coords.shape[2]} dimensions, "
            f"the model was fitted on {model.n_vars_} columns"
        )
    if not np.all(np.isfinite(coords)):
        frame = int(np.flatnonzero(~np.all(np.isfinite(coords), axis=(1, 2)))[0])
        raise ValueError(f"{where}: coords holds NaN or inf (first in frame {frame}); clean and align the data first")
    return coords, markers


def residual_before(model, X, step):
    """What the first ``step - 1`` components of ``model`` leave of ``X``, shape (n_frames, n_vars).

    ``X - model.inverse_transform(model.transform(X)[:, :step - 1])``: the centred
    data at step 1, the residual the model's component ``step`` was found on after.
    """
    n_components = len(model.directions_)
    if isinstance(step, bool) or not isinstance(step, (int, np.integer)) or not 1 <= step <= n_components:
        raise ValueError(f"residual_before: step must be an integer from 1 to {n_components}, got {step!r}")
    X = np.asarray(X, dtype=np.float64)
    return X - model.inverse_transform(model.transform(X)[:, : step - 1])


def _pool_rows(components, pool, step):
    """Candidates at ``step``: the guide set's unused components, then the pool's others.

    components : list of (name, markers, axes, columns) of the model's components
    pool : the same of config ``guide_candidates`` (may be empty)

    A pool candidate with the columns of one of the guide set's components is that
    component (source "guide set and candidates" when not used yet, left out when used).
    """
    rows = []
    for index, (name, group, axes, columns) in enumerate(components):
        if index >= step - 1:
            rows.append([name, "guide set", group, axes, columns, index == step - 1])
    for name, group, axes, columns in pool:
        if not any(np.array_equal(component[3], columns) for component in components):
            rows.append([name, "candidates", group, axes, columns, False])
            continue
        for row in rows:
            if row[1] == "guide set" and np.array_equal(row[4], columns):
                row[1] = "guide set and candidates"
    return rows


def inspect_guides(model, coords, markers, guide_set, *, candidates=None, guide_set_name=None):
    """The inspection sheets of a fitted guided model, one step per component.

    Parameters
    ----------
    model : gnome.Model
        A guided model fitted on ``coords`` (or loaded from its model file) with
        ``guide_set``; its degree is the degree of every component inspected.
    coords : ndarray, shape (n_frames, n_markers, n_dims)
        The aligned coordinates the model was fitted on, every value finite.
    markers : sequence of str, the marker names of ``coords``.
    guide_set : list of ``{name, markers, axes}``, the model's guide set (config
        ``guide_sets``); its first ``len(model.directions_)`` components are the steps.
    candidates : dict name -> ``{markers, axes}``, optional
        Further candidate guides (config ``guide_candidates``).
    guide_set_name : str, optional, the guide set's name in config (``"paper"``), for
        the result and the messages.

    Returns
    -------
    GuideInspection

    Raises
    ------
    ValueError
        A guide or candidate names a marker not in ``markers`` (the message names the
        guide set or the candidates, the guide and the marker), the model was fitted
        with other guide columns than ``guide_set`` gives, or the model is plain.
    """
    label = "guide set" if guide_set_name is None else f"guide set {str(guide_set_name)!r}"
    where = f"inspect_guides, {label}"
    coords, markers = _check_model(model, coords, markers, where)
    n_frames, n_markers, n_dims = coords.shape
    n_steps = len(model.directions_)
    columns, names, _ = resolve_guide_set(guide_set, markers, n_components=n_steps, name=label, n_dims=n_dims)
    for k, (expected, used) in enumerate(zip(columns, model.guide_columns_)):
        if not np.array_equal(np.asarray(expected), np.asarray(used)):
            raise ValueError(
                f"{label}, component {names[k]!r}: the model's component {k + 1} is guided by columns "
                f"{np.asarray(used).tolist()}, the guide set gives {np.asarray(expected).tolist()}; "
                "the model was not fitted with this guide set"
            )
    components = [
        (names[k], [str(m) for m in guide_set[k]["markers"]], guide_set[k].get("axes"), columns[k])
        for k in range(n_steps)
    ]
    pool = []
    if candidates:
        if not isinstance(candidates, Mapping):
            raise ValueError(f"config guide_candidates: must map names to {{markers, axes}}, got {candidates!r}")
        pool = candidate_pool(candidates, markers, n_dims=n_dims, label="config guide_candidates, candidate")
    X = coords.reshape(n_frames, -1)
    degree = int(model.degree_)
    total = float(np.sum((X - model.mean_) ** 2))
    if total <= 0.0:
        raise ValueError(f"{where}: coords has no variance: every frame is the same")
    neutral = model.mean_.reshape(n_markers, n_dims)
    steps = []
    for step in range(1, n_steps + 1):
        residual = residual_before(model, X, step)
        left = float(np.einsum("ij,ij->", residual, residual))
        plain = Model(1, degree=degree).fit(residual)
        extremes = plain.inverse_transform(np.array([[plain.score_min_[0]], [plain.score_max_[0]]]))
        rows = _pool_rows(components, pool, step)
        shares = candidate_shares(residual, [(r[0], r[2], r[3], r[4]) for r in rows], degree=degree, total=total)
        table = pd.DataFrame(
            {
                "name": [r[0] for r in rows],
                "source": [r[1] for r in rows],
                "markers": [r[2] for r in rows],
                "axes": [r[3] for r in rows],
                "explained": [share for _, share in shares],
                "chosen_by_config": [r[5] for r in rows],
            }
        )
        steps.append(
            InspectionStep(
                step=step,
                chosen=names[step - 1],
                remaining=left / total,
                plain_share=float(plain.variance_explained_[0]),
                direction=np.asarray(plain.directions_[0], dtype=np.float64).copy(),
                score_range=(float(plain.score_min_[0]), float(plain.score_max_[0])),
                low=neutral + extremes[0].reshape(n_markers, n_dims),
                high=neutral + extremes[1].reshape(n_markers, n_dims),
                candidates=table,
            )
        )
    name = None if guide_set_name is None else str(guide_set_name)
    return GuideInspection(guide_set=name, degree=degree, markers=markers, neutral=neutral.copy(), steps=steps)
