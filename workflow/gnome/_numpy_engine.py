"""The numpy engine of :class:`gnome.Model`: the sequential procedure in numpy, for small inputs.

``X0`` is ``X - mean`` and the residual ``R`` starts as ``X0``; for each component in turn:

1. the direction ``d`` is the top eigenvector of the guide columns' cross
   products ``C = R[:, G]^T R[:, G]``, its largest entry made positive (a plain
   model, whose guide is all columns, updates ``C`` instead: ``R - Q M`` has
   ``C - M^T M``, as Q is orthonormal and ``M = Q^T R``);
2. the score ``s = R[:, G] @ d`` is standardized, ``z = (s - mean(s)) / std(s)``;
3. the monomial basis ``P = [1, z, ..., z**degree]`` is factored as ``P = Q T``
   (Householder QR: the columns of Q are orthonormal to rounding whatever the
   condition of P);
4. the least-squares prediction of every column of ``R`` from ``P`` is
   ``Q M`` with ``M = Q^T R``; its coefficients on the monomials are
   ``B = T^-1 M``, by back substitution (no normal equations, no inverse);
5. ``R -= Q M``, and ``|R|^2 = |R|^2 - |M|^2`` is the sum of squares left.

The residual is never written out: with the bases ``Q_1..Q_k`` side by side in
``Q*`` and their projections stacked in ``M*``, it is ``R = X0 - Q* M*``, so the
guide columns ``R[:, G] = X0[:, G] - Q* M*[:, G]``, a plain score
``R @ d = X0 @ d - Q* (M* d)`` and the projection ``Q^T R = Q^T X0 - (Q^T Q*) M*``
each take one read of X0 and no copy of it.  When the sum of squares left falls
below :data:`DOWNDATE_SHARE` of the last one computed in full, ``R`` is formed
once and its sum of squares (and a plain model's ``C``) recomputed from it, so the
updates never lose more than a few digits to cancellation.

``X0`` is one float64 copy of X, centred on the first frame before the mean is
taken, so coordinates far from the origin (markers at 1.6 m moving by
millimetres) lose nothing to cancellation.  :func:`centre` makes it once for
several fits on the same X (:func:`gnome.model.fit_models`: a plain model's
first ``C`` is then formed once too).  At its peak a fit holds about two float64
copies of X besides X, which is why :class:`gnome.Model` takes this engine for
small inputs only and the compiled engine (:mod:`gnome._engine`), which never
copies X, above them.

BLAS runs on one thread during a fit (:func:`one_blas_thread`): a multi-threaded
BLAS may split a sum between threads, and then the last bits would depend on the
thread count.
"""

from __future__ import annotations

import threading
from contextlib import contextmanager

import numpy as np
from threadpoolctl import ThreadpoolController

from ._contract import (
    DEGENERATE_SHARE,
    RANK_TOLERANCE,
    Fitted,
    check_finite,
    fix_sign,
    no_data_variance_error,
    no_variance_error,
    rank_error,
    score_variance_error,
)

#: The residual's sum of squares is recomputed from the residual itself (and a plain
#: model's cross products with it) when its update falls below this share of the
#: last sum computed in full: an update then holds all but about 3 of its digits.
DOWNDATE_SHARE = 1e-3

_blas_lock = threading.Lock()
_blas = []
_lapack = []
_inside = threading.local()


@contextmanager
def one_blas_thread():
    """BLAS on one thread while the block runs; the limit is process-wide, so one block at a time.

    Blocks nest: an inner one (a fit within a batch of fits) costs nothing.
    """
    if getattr(_inside, "active", False):
        yield
        return
    with _blas_lock:
        if not _blas:
            # scipy's LAPACK (the QR of the monomials) brings a BLAS of its own: it is loaded
            # before the limit's libraries are listed, so the limit holds for it too.  Loaded
            # here rather than with the module: it takes about 0.2 s, which only a fit needs.
            from scipy.linalg import lapack

            _lapack.append(lapack)
            _blas.append(ThreadpoolController().select(user_api="blas"))
        with _blas[0].limit(limits=1):
            _inside.active = True
            try:
                yield
            finally:
                _inside.active = False


class Centred:
    """``X0 = X - mean``, shape (n_frames, n_vars), float64, its mean and ``|X0|^2``; made by :func:`centre`.

    ``cross`` (``X0^T X0``, what a plain model starts from) is formed on first use
    and kept, for every plain fit on the same X.
    """

    def __init__(self, data, mean, total):
        self.data, self.mean, self.total = data, mean, total
        self._cross = None

    @property
    def cross(self):
        if self._cross is None:
            self._cross = self.data.T @ self.data
        return self._cross


def centre(X, *, overwrite=False):
    """:class:`Centred` of ``X``, shape (n_frames, n_vars): one float64 copy, centred on the first frame first.

    overwrite : centre X itself instead of a copy, when it is float64, C-ordered and writable.
    """
    if overwrite and X.dtype == np.float64 and X.flags.c_contiguous and X.flags.writeable:
        data = X
    else:
        data = np.array(X, dtype=np.float64, order="C")
    shift = data[0].copy()
    data -= shift
    offset = data.mean(axis=0)
    data -= offset
    total = _sum_of_squares(data)
    if not np.isfinite(total):
        check_finite(X)
    if total <= 0.0:
        raise no_data_variance_error()
    return Centred(data, shift + offset, total)


def fit_components(X, *, guides, n_components, degree, label, centred=None, residual_after=None, residual_out=None):
    """The sequential procedure on ``X``, shape (n_frames, n_vars); see the module docstring.

    guides : None (plain) or a list of n_components integer column arrays.
    label : callable giving a component's name for error messages.
    centred : :func:`centre` of X, when several fits share it (X is then not read).
    residual_after : None, or k (1..n_components): the result's ``residual`` is then
        the residual after k components, shape (n_frames, n_vars), ``X0`` minus the
        fit's prediction (in sample, ``X - inverse_transform(transform(X)[:, :k])``).
    residual_out : None, or a float64 C-ordered array of that shape to write it into.
    """
    with one_blas_thread():
        if centred is None:
            centred = centre(X)
        return _fit(centred, guides, n_components, degree, label, residual_after, residual_out)


def _fit(centred, guides, n_components, degree, label, residual_after, residual_out):
    X0, total = centred.data, centred.total
    n = X0.shape[0]
    width = degree + 1
    floor = DEGENERATE_SHARE * total
    directions, coefficients = [], []
    stats = np.zeros((4, n_components))
    remaining = np.zeros(n_components)
    bases = np.empty((n, n_components * width))
    projections = np.empty((n_components * width, X0.shape[1]))
    residual = None
    left, computed = total, total  # the sum of squares left, and the last one computed in full
    if guides is None:
        cross = centred.cross.copy()
    for k in range(n_components):
        used = k * width
        earlier, earlier_projections = bases[:, :used], projections[:used]
        if guides is None:
            columns = None
            if left <= floor:
                raise no_variance_error(label(k), columns)
            direction = fix_sign(np.linalg.eigh(cross)[1][:, -1])
            scores = X0 @ direction
            if used:
                scores -= earlier @ (earlier_projections @ direction)
        else:
            columns = guides[k]
            guide = X0[:, columns]
            if used:
                guide -= earlier @ earlier_projections[:, columns]
            guide_cross = guide.T @ guide
            if float(np.trace(guide_cross)) <= floor:
                raise no_variance_error(label(k), columns)
            direction = fix_sign(np.linalg.eigh(guide_cross)[1][:, -1])
            scores = guide @ direction
            del guide
        score_mean, score_std = float(scores.mean()), float(scores.std())
        if score_std <= np.sqrt(floor / n):
            raise score_variance_error(label(k))
        basis, triangular = _monomial_qr((scores - score_mean) / score_std, width)
        diagonal = np.abs(np.diag(triangular))
        if not np.all(np.isfinite(triangular)) or np.any(diagonal <= RANK_TOLERANCE * diagonal.max()):
            raise rank_error(label(k), degree)
        basis_rows = basis.T
        projection = basis_rows @ X0
        if used:
            projection -= (basis_rows @ earlier) @ earlier_projections
        bases[:, used : used + width] = basis
        projections[used : used + width] = projection
        left -= _sum_of_squares(projection)
        if guides is None:
            cross -= projection.T @ projection
        precise = left < DOWNDATE_SHARE * computed
        if precise or k + 1 == residual_after:
            # One array (new, or the caller's): the prediction is written there, then subtracted from X0.
            into = residual_out if k + 1 == residual_after else None
            formed = np.matmul(bases[:, : used + width], projections[: used + width], out=into)
            np.subtract(X0, formed, out=formed)
            if precise:
                left = computed = _sum_of_squares(formed)
                if guides is None:
                    cross = formed.T @ formed
            if k + 1 == residual_after:
                residual = formed
            del formed
        coefficients.append(_solve_upper(triangular, projection))
        directions.append(direction)
        stats[:, k] = score_mean, score_std, scores.min(), scores.max()
        remaining[k] = left
    return Fitted(
        centred.mean, total, remaining, directions, coefficients, *stats, routes=("qr",) * n_components,
        residual=residual,
    )


def _monomial_qr(z, width):
    """Householder QR ``P = Q T`` of the monomials ``P = [1, z, ..., z**(width - 1)]``, shape (n, width).

    LAPACK's ``dgeqrf`` and ``dorgqr``, as ``numpy.linalg.qr`` calls them, on a
    Fortran-ordered P built in place, without numpy's copies around the calls
    (those took most of the time on a few thousand frames).
    """
    lapack = _lapack[0]  # loaded by one_blas_thread, which every fit runs in
    monomials = np.empty((z.size, width), order="F")
    monomials[:, 0] = 1.0
    monomials[:, 1] = z
    for power in range(2, width):
        np.multiply(monomials[:, power - 1], z, out=monomials[:, power])
    factored, tau, _, info = lapack.dgeqrf(monomials, overwrite_a=True)
    if info != 0:
        raise RuntimeError(f"LAPACK dgeqrf failed with info {info}")
    triangular = np.triu(factored[:width])
    basis, _, info = lapack.dorgqr(factored, tau, overwrite_a=True)
    if info != 0:
        raise RuntimeError(f"LAPACK dorgqr failed with info {info}")
    return basis, triangular


def _sum_of_squares(array):
    flat = array.reshape(-1)
    return float(flat @ flat)


def _solve_upper(triangular, right):
    """``triangular^-1 @ right`` for an upper triangular matrix, by back substitution."""
    solution = np.empty_like(right)
    for row in range(triangular.shape[0] - 1, -1, -1):
        solution[row] = (right[row] - triangular[row, row + 1 :] @ solution[row + 1 :]) / triangular[row, row]
    return solution
