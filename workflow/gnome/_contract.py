"""What both fitting engines of :class:`gnome.Model` share: their result, tolerances and errors.

The numpy engine (:mod:`gnome._numpy_engine`) and the compiled engine
(:mod:`gnome._engine`) take the same checked input and return the same
:class:`Fitted`; they refuse degenerate data with the same messages, decided by
the same tolerances.  This module imports nothing of gnome and nothing beyond numpy.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# A guide whose residual sum of squares is below this share of the total is empty.
DEGENERATE_SHARE = 1e-24
# Basis columns whose QR diagonal falls below this share of the largest are
# linearly dependent: the score takes too few distinct values.
RANK_TOLERANCE = 1e-10
# check_finite reads X in row blocks of about this many values, never a whole-X mask.
CHECK_BLOCK_VALUES = 1 << 18


@dataclass
class Fitted:
    """An engine's result; ``total`` is ``|X0|^2`` and ``remaining[k]`` the residual's
    sum of squares after component k, both over all frames; ``routes`` names, per
    component, how its least squares was solved (the values of ``Model.fit_routes_``);
    ``residual`` is the in-sample residual an engine was asked for, else None."""

    mean: np.ndarray
    total: float
    remaining: np.ndarray
    directions: list
    coefficients: list
    score_mean: np.ndarray
    score_std: np.ndarray
    score_min: np.ndarray
    score_max: np.ndarray
    routes: tuple
    residual: np.ndarray | None = None


def check_finite(X, name="X"):
    """Refuse NaN or inf in ``X``, block by block, naming the first bad frame and column."""
    rows = max(1, CHECK_BLOCK_VALUES // max(X.shape[1], 1))
    for start in range(0, X.shape[0], rows):
        bad = ~np.isfinite(X[start : start + rows])
        if bad.any():
            count = sum(int((~np.isfinite(X[s : s + rows])).sum()) for s in range(0, X.shape[0], rows))
            frames, columns = np.nonzero(bad)
            raise ValueError(
                f"{name} holds {count} NaN or inf values (first at frame {start + frames[0]}, "
                f"column {columns[0]}); fill or drop missing samples before fitting"
            )


def fix_sign(direction):
    """The unit vector with its largest entry (in absolute value) positive, C-contiguous."""
    largest = np.argmax(np.abs(direction))
    if direction[largest] < 0:
        direction = -direction
    return np.ascontiguousarray(direction)


def no_data_variance_error():
    return ValueError("X has no variance: every frame is the same")


def no_variance_error(label, columns):
    where = "all columns" if columns is None else f"the guide columns {columns.tolist()}"
    return ValueError(
        f"component {label}: {where} have no variance left in the residual "
        "(constant, or fully explained by earlier components)"
    )


def score_variance_error(label):
    return ValueError(f"component {label}: its score has no variance")


def rank_error(label, degree):
    return ValueError(
        f"component {label}: its score takes fewer than {degree + 1} distinct values, "
        f"too few for a degree-{degree} polynomial"
    )
