"""The compiled engine of :class:`gnome.Model`: the sequential procedure without residual copies.

:class:`gnome.Model` takes it for inputs above a size threshold (``solver="auto"``)
or when asked (``solver="compiled"``); :mod:`gnome._numpy_engine` is the same
procedure as written, for small inputs.  Both return a
:class:`gnome._contract.Fitted`.  numba is imported by the first compiled loop
called (:func:`_compiled`), so importing this module does not load it.  It is one
module of some 700 lines on purpose: its four procedures share the passes, the
residual operator and the thread policy below, and split apart each would reach
into the others' private helpers.

The naive procedure rewrites the whole residual ``R`` after every component.
Here the residual is never materialised.  With ``X0 = X - mean`` and, for each
fitted component j, an orthonormal basis ``Q_j`` (rows: (degree + 1) x
n_frames) of the polynomials of its score and the projection ``M_j = Q_j R_j``
of the residual at that step, the residual is ``R = X0 - sum_j Q_j^T M_j``
(kept as ``sum_j F_j^T W_j`` for any basis F_j of the same polynomials).  The
coefficients on the monomial basis ``P_j = T_j^T Q_j`` of the standardized score
are ``B_j = T_j^-1 M_j`` (thin QR, or the Cholesky factor of the Gram matrix of
a nearly orthonormal basis; never normal equations of the monomials).  The thin QRs are
Gram-Schmidt with reorthogonalisation ("twice is enough": orthonormal to
rounding for any basis of full numerical rank).

Guided models (any degree, with or without the covariance) read X twice in all, and copy one
guide's columns at a time:

1. one pass for the mean and the total sum of squares;
2. per component, its guide columns ``X0[:, G]``; with the Gram matrix of the
   bases, ``M_j = Q_j X0 - sum_{i<j} (Q_j Q_i^T) M_i``, so the guide's residual
   ``X0[:, G] - sum_j Q_j^T M_j[:, G]`` needs those columns only, and the
   direction, the score and its basis follow without reading the rest of X;
3. one pass for ``Q X0`` of all bases at once, and the same recursion gives
   every ``M_j``.

Plain models keep the residual covariance ``C`` (updated by ``C -= M^T M``) and
take each direction as its top eigenvector, or find it with a Lanczos solver
without any covariance (``covariance=False``).  Linear plain models need nothing
but the covariance, whose eigenvectors are the directions, and one final pass
for the range of the scores.  Polynomial plain models read X once per
component: the pass that computes the score ``s = R d`` block by block also
accumulates ``F X`` for a basis ``F`` of the polynomials of ``s`` fixed before
the pass (the normalized Hermite polynomials of ``s / sd``, nearly orthonormal
for a score whose standard deviation ``sd`` is known from ``C``; the rows for 1
and s need no pass, ``1^T R = 0`` and ``s^T R = d^T C``), their Gram matrix
``F F^T`` and their products with the earlier components' bases.  With the
Cholesky factor U of the Gram matrix, ``F = U^T Q`` for orthonormal rows Q that
are never formed: ``Q R = U^-T F R``, the monomial basis is an exact triangular
transform of F, and F itself is kept as the component's basis.  The Gram matrix
squares cond(U), so above ``GRAM_CONDITION_LIMIT`` the rows of F are
orthonormalised instead (the thin QR ``F = T_F^T Q``); ``Q R = T_F^-T F R``
multiplies rounding errors by cond(T_F), so when that exceeds
``BASIS_CONDITION_LIMIT`` the component takes a second pass for ``Q R`` itself.

Sums of squares and covariances are taken about the first frame in row blocks
converted to float64, so coordinates far from the origin lose nothing to
cancellation, float32 input is neither upcast whole nor copied, and the large
buffers are one block per lane and a few rows of n_frames values per component.

Threads: the passes are compiled loops (:mod:`gnome._kernels`) that split
their blocks between two lanes, each summing its own in a fixed order, so
every number is the same on one core or many.  During a fit BLAS runs on one
thread and the lanes run at once on numba's threads, each calling BLAS for its
blocks: one lane centres its next block while the other multiplies, which one
multi-threaded BLAS call per block cannot do, and no Python thread has to be
woken.  The Lanczos solver's passes are numpy products on every BLAS thread.
"""

from __future__ import annotations

import threading
from contextlib import contextmanager

import numpy as np
from scipy.linalg.lapack import dsyevr
from scipy.sparse.linalg import LinearOperator, svds
from threadpoolctl import ThreadpoolController

from ._contract import (
    DEGENERATE_SHARE,
    RANK_TOLERANCE,
    Fitted,
    check_finite,
    fix_sign as _fix_sign,
    no_data_variance_error,
    no_variance_error as _no_variance_error,
    rank_error as _rank_error,
    score_variance_error,
)

# The values of ``covariance``: True keeps the n_vars x n_vars covariance of the
# residual, False never forms it, "auto" keeps it up to MAX_COVARIANCE_VARS variables.
COVARIANCE_CHOICES = ("auto", True, False)
MAX_COVARIANCE_VARS = 4096
# A working block holds about this many float64 values (2 MiB): small enough to
# stay in cache between the operations of one pass, large enough for BLAS.
BLOCK_VALUES = 1 << 18
# Blocks of the projection passes are larger: their BLAS calls need the size,
# and each block is read from memory once all the same.
LARGE_BLOCK_VALUES = 1 << 20
# A centred block of the covariance pass (1 MiB) stays in L2 from its centring to dsyrk.
COVARIANCE_BLOCK_VALUES = 1 << 17
MIN_BLOCK_ROWS = 64
# Up to this size X stays in cache between passes, and the plain polynomial pass
# multiplies its chunks with BLAS after forming their scores (else it fuses both).
IN_CACHE_BYTES = 32 << 20
# Its chunks hold at most this many values (256 KiB).
CACHED_CHUNK_VALUES = 1 << 15
# A block buffer holds at most 1/MAX_BLOCK_SHARE of X's bytes, so small inputs
# still stream; the first pass, which runs before any other large array
# exists, may take 1/FIRST_PASS_SHARE.
MAX_BLOCK_SHARE = 8
FIRST_PASS_SHARE = 4
# Guided models copy one guide's columns at a time; linear guided models whose
# largest guide holds more than this share of the columns work on the
# covariance instead.
MAX_GUIDE_SHARE = 0.5
# The one-pass regression multiplies rounding errors by the condition number of
# the basis fixed before the pass; above this the component takes a second pass.
BASIS_CONDITION_LIMIT = 1e3
# Taken from the basis's Gram matrix, that factor is squared: above this the
# basis is orthonormalised first.
GRAM_CONDITION_LIMIT = 1e2
# Passes split their blocks between this many lanes (block i to lane i % LANES),
# each summing its blocks in order, so the sums are the same whether the lanes
# run at once or one after the other.
LANES = 2


def block_rows(X, values=BLOCK_VALUES, *, buffered=True, share=MAX_BLOCK_SHARE):
    """Rows of a block of about ``values`` values; the float64 buffer of a block that needs
    one (``buffered``) takes at most 1/share of X's bytes."""
    n, p = X.shape
    rows = values // max(p, 1)
    if buffered:
        rows = min(rows, -(-n * X.itemsize // (8 * share)))
    return max(1, min(n, max(MIN_BLOCK_ROWS, rows)))


def blocks(X, rows=None):
    """Row blocks of ``X`` as float64 arrays (views of float64 input)."""
    rows = rows or block_rows(X)
    for start in range(0, X.shape[0], rows):
        yield start, np.asarray(X[start : start + rows], dtype=np.float64)


class _Lanes:
    """The BLAS thread limit of a fit and the threads its compiled loops take.

    Inside :meth:`active` BLAS runs on one thread, and the compiled loops, whose
    lanes call BLAS themselves, take the threads BLAS had before: so BLAS wakes
    no worker thread on a core a lane needs.  Two lanes on one thread each beat
    one BLAS call on two threads per block: one lane centres its next block or
    forms its scores while the other multiplies.
    """

    def __init__(self):
        self.lock = threading.Lock()
        self.blas = None
        # The threads BLAS had before the fit, which the compiled loops take (None: outside a fit).
        self.threads = None

    @contextmanager
    def active(self):
        # One fit at a time: the BLAS limit is process-wide and must be restored in order.
        with self.lock:
            if self.blas is None:
                self.blas = ThreadpoolController().select(user_api="blas")
            self.threads = min((library["num_threads"] for library in self.blas.info()), default=1)
            try:
                with self.blas.limit(limits=1):
                    yield
            finally:
                self.threads = None


_lanes = _Lanes()


def _compiled(*, blas=False):
    """The compiled loops (numba is imported on first use), on the threads BLAS had before the fit.

    Outside a fit BLAS keeps its threads, so loops whose lanes call BLAS
    (``blas``) run their lanes one after the other.
    """
    from gnome import _kernels

    most = _kernels.numba.config.NUMBA_NUM_THREADS
    if _lanes.threads is not None:
        threads = min(_lanes.threads, most)
    else:
        threads = 1 if blas else most
    _kernels.numba.set_num_threads(threads)
    return _kernels


def _lane_rows(X, values=LARGE_BLOCK_VALUES, *, buffered=True, share=MAX_BLOCK_SHARE * LANES):
    """Rows of the blocks of a pass split between the lanes: no more than a lane's share of the
    frames, so that both lanes have work; the buffers of all lanes (``buffered``) take at most
    LANES/share of X's bytes."""
    return max(1, min(block_rows(X, values, buffered=buffered, share=share), -(-X.shape[0] // LANES)))


def _needs_copy(X):
    """Whether the compiled passes must convert blocks of X to float64 (float32 or strided X)."""
    return X.dtype != np.float64 or not X.flags.c_contiguous


# ---------------------------------------------------------------------- small algebra
def _top_eigenvectors(matrix, count):
    """Unit eigenvectors of the ``count`` largest eigenvalues of a symmetric matrix, largest
    first, as columns.

    LAPACK's dsyevr for that subset alone (MRRR) costs a third of a full
    decomposition; inside a fit all BLAS runs on one thread, so scipy's OpenBLAS
    and numpy's do not contend for the cores.
    """
    size = matrix.shape[0]
    count = min(count, size)
    _, vectors, found, _, info = dsyevr(matrix, compute_v=1, range="I", il=size - count + 1, iu=size)
    if info != 0 or found != count or not np.all(np.isfinite(vectors[:, :count])):
        _, vectors = np.linalg.eigh(matrix)  # LAPACK's divide and conquer
        return vectors[:, ::-1][:, :count]
    return vectors[:, :count][:, ::-1]


def _top_eigenvector(matrix):
    """Unit eigenvector of the largest eigenvalue of a symmetric matrix, largest entry positive."""
    return _fix_sign(_top_eigenvectors(matrix, 1)[:, 0])


def _solve_upper(triangular, right):
    """``triangular^-1 @ right`` for an upper triangular matrix, by back substitution."""
    return _compiled().solve_upper(triangular, np.ascontiguousarray(right, dtype=np.float64), False)


def _orthonormal_rows(rows, out=None):
    """Thin QR of ``rows.T`` (rows: shape (m, n)): ``Q`` (m, n) with orthonormal rows and
    upper triangular ``T`` (m, m) with ``rows = T^T Q``, i.e. ``rows.T = Q.T T``.

    Classical Gram-Schmidt with one reorthogonalisation ("twice is enough",
    Giraud, Langou and Rozloznik 2005), compiled: the rows of Q are orthonormal
    to rounding whenever ``rows`` has full numerical rank.  A row dependent on
    the earlier ones gives a diagonal of rounding size (checked by the caller).
    ``out`` (C-contiguous float64, may be ``rows`` itself) receives Q.
    """
    if out is None:
        Q = np.array(rows, dtype=np.float64, order="C")
    else:
        Q = out
        if Q is not rows:
            Q[...] = rows
    return Q, _compiled().orthonormal_rows(Q)


def _is_full_rank(triangular):
    return bool(_compiled().is_full_rank(triangular, RANK_TOLERANCE))


def _checked_stats(score_mean, score_std, n, floor, label):
    if score_std <= np.sqrt(floor / n):
        raise score_variance_error(label)
    return score_mean, score_std


def _score_basis(scores, score_mean, score_std, degree, label, out):
    """Orthonormal rows ``Q`` (into ``out``) and returns ``T`` with ``P = Q^T T`` for the
    monomial basis P of the standardized score."""
    _compiled().power_rows(scores, score_mean, score_std, out)
    _, T = _orthonormal_rows(out, out=out)
    if not _is_full_rank(T):
        raise _rank_error(label, degree)
    return T


# ---------------------------------------------------------------------- passes over X
def _first_pass(X, *, covariance):
    """Mean, total sum of squares and optionally the covariance (cross-products about the mean), in one pass.

    Sums are taken about the first frame, which keeps the cancellation small
    when the coordinates are far from the origin (markers at 1.6 m).  NaN or inf
    anywhere makes the sums non-finite, which is checked once at the end.
    Both are compiled loops; with the covariance, each lane centres a block
    and multiplies it by itself.
    """
    n, p = X.shape
    shift = np.array(X[0], dtype=np.float64)
    if covariance:
        sums, cross = _covariance_pass(X, shift)
        finite = np.all(np.isfinite(sums)) and np.all(np.isfinite(np.diag(cross)))
    else:
        sums, squares = _compiled().shifted_moments(X, shift)
        finite = np.all(np.isfinite(sums)) and np.all(np.isfinite(squares))
    if not finite:
        check_finite(X)
    offset = sums / n
    mean = shift + offset
    if covariance:
        cross -= n * np.outer(offset, offset)
        total = float(np.trace(cross))
    else:
        cross = None
        total = float(squares.sum() - n * (offset @ offset))
    return mean, total, cross


def _covariance_pass(X, shift):
    """Column sums and cross-products of ``X - shift``, by blocks split between the lanes (compiled)."""
    rows = _lane_rows(X, COVARIANCE_BLOCK_VALUES, share=FIRST_PASS_SHARE * LANES)
    return _compiled(blas=True).covariance_moments(X, shift, rows, LANES)


def _subtract_product(out, left, rows):
    """``out -= left @ rows`` in blocks of frames (columns of ``out``), so the product never
    takes more than 1/MAX_BLOCK_SHARE of the size of ``out``."""
    size = max(MIN_BLOCK_ROWS, min(BLOCK_VALUES // max(out.shape[0], 1), -(-out.shape[1] // MAX_BLOCK_SHARE)))
    for start in range(0, out.shape[1], size):
        out[:, start : start + size] -= left @ rows[:, start : start + size]


def _project_pass(X, mean, Q):
    """``Q @ (X - mean)`` for rows Q of shape (m, n_frames), in one pass: shape (m, n_vars).

    The products are linear in X, so centring after the product loses little:
    the rounding error grows with |mean| / spread, not with its square.
    """
    rows = _lane_rows(X, buffered=_needs_copy(X))
    if _lanes.threads is None:
        # Outside a fit (the Lanczos solver) numpy's BLAS keeps its threads for each block.
        product = sum(Q[:, start : start + len(block)] @ block for start, block in blocks(X, rows))
    else:
        Q = np.ascontiguousarray(Q, dtype=np.float64)
        product = _compiled(blas=True).project_rows(X, Q, rows, LANES, _needs_copy(X))
    product -= np.outer(Q.sum(axis=1), mean)
    return product


def _times_pass(X, mean, W):
    """``(X - mean) @ W`` for W of shape (n_vars, m), in one pass: shape (n_frames, m), Fortran
    order.  Only the Lanczos solver needs it, outside the lanes: numpy's BLAS keeps its threads."""
    rows_of_w = np.ascontiguousarray(W.T, dtype=np.float64)
    out = np.empty((W.shape[1], X.shape[0]))
    for start, block in blocks(X, _lane_rows(X, buffered=_needs_copy(X))):
        np.matmul(rows_of_w, block.T, out=out[:, start : start + len(block)])
    out -= (mean @ W)[:, None]
    return out.T


def _score_pass(X, mean, direction, residual, scale, first, hermite):
    """One pass of a plain polynomial component: its score ``s = R d``, the Hermite rows ``F``
    of ``s / scale``, their Gram matrix and ``F[first:] @ R``.

    ``F`` (degree + 1, n_frames), written to ``hermite``, are the normalized
    probabilists' Hermite polynomials of ``s / scale`` (orthonormal for a normal
    score), formed frame by frame as the score is, so each frame of X is read
    from memory once (a compiled loop, :mod:`gnome._kernels`; X that stays in
    cache is read chunk by chunk for the scores and again, from cache, by
    BLAS).  What the fitted components take from the score and from the
    products is read from their basis rows in the same loop.  Returns ``s``,
    ``F[first:] @ R`` (shape (degree + 1 - first, n_vars)), the scores' sum,
    sum of squares, minimum and maximum, and ``F F^T``.
    """
    scores = np.empty(X.shape[0])
    constant = float(mean @ direction)
    arguments = (X, mean, constant, direction, residual.fitted(), residual.offset_weights(direction), 1.0 / scale, first, hermite, scores)
    if X.nbytes <= IN_CACHE_BYTES:
        # A chunk read for its scores is still in L2 when BLAS multiplies it.
        chunk_rows = block_rows(X, CACHED_CHUNK_VALUES, share=MAX_BLOCK_SHARE * LANES)
        product, summary, gram, cross = _compiled(blas=True).score_products_in_cache(*arguments, chunk_rows, _needs_copy(X))
    else:
        product, summary, gram, cross = _compiled().score_products(*arguments)
    # F R = F X0 - (F F_fitted^T) W_fitted.
    if residual.size:
        product -= cross @ residual.weights[: residual.size]
    return scores, product, summary, gram


# ---------------------------------------------------------------------- the residual
class _Residual:
    """The residual ``X0 - sum_j F_j^T W_j`` as an operator, never materialised.

    Each fitted component keeps the rows F_j of a basis of its score's
    polynomials and weights W_j with ``F_j^T W_j = Q_j^T M_j`` (``W_j = M_j`` for
    orthonormal rows, ``U_j^-1 M_j`` for rows ``F_j = U_j^T Q_j``).  They are
    stacked in ``bases`` (rows, n_frames) and ``weights`` (rows, n_vars), of
    which the first ``size`` rows are filled.
    """

    def __init__(self, X, mean, capacity):
        self.X = X
        self.mean = mean
        self.bases = np.empty((capacity, X.shape[0]))
        self.weights = np.empty((capacity, X.shape[1]))
        self.size = 0

    def add(self, rows, weights):
        """Record the weights of a basis already written to ``bases[size : size + rows]``."""
        self.weights[self.size : self.size + rows] = weights
        self.size += rows

    def fitted(self):
        """The basis rows of the fitted components, shape (size, n_frames)."""
        return self.bases[: self.size]

    def offset_weights(self, vector):
        """``W @ vector``: the fitted components take ``F^T (W @ vector)`` from ``X0 @ vector``."""
        return self.weights[: self.size] @ vector

    def offsets(self, vector):
        """``sum_j F_j^T (W_j @ vector)``, what the fitted components take from ``X0 @ vector``."""
        return self.offset_weights(vector) @ self.fitted()

    def times(self, vector):
        """``R @ vector`` for a vector over all columns."""
        out = _times_pass(self.X, self.mean, vector[:, None])[:, 0]
        if self.size:
            out -= self.offsets(vector)
        return out

    def transpose_times(self, vector):
        """``R^T @ vector`` for a vector over frames."""
        out = _project_pass(self.X, self.mean, vector[None, :])[0]
        if self.size:
            out -= (self.fitted() @ vector) @ self.weights[: self.size]
        return out

    def remove_fitted(self, product, rows):
        """``rows @ R`` from ``rows @ X0`` (``product``), in place."""
        if self.size:
            product -= (rows @ self.fitted().T) @ self.weights[: self.size]
        return product

    def project(self, Q):
        """``Q @ R`` for rows Q."""
        return self.remove_fitted(_project_pass(self.X, self.mean, Q), Q)


def _lanczos_direction(residual, n, p, label):
    """First right singular vector of the residual operator and its singular value (ARPACK, deterministic start)."""
    operator = LinearOperator(
        (n, p),
        matvec=lambda v: residual.times(np.ravel(v)),
        rmatvec=lambda u: residual.transpose_times(np.ravel(u)),
        dtype=np.float64,
    )
    start = np.full(min(n, p), 1.0 / np.sqrt(min(n, p)))
    # svds starts from a vector of length min(n, p): make it deterministic.
    try:
        _, singular, vt = svds(operator, k=1, tol=0, v0=start, solver="arpack", maxiter=10 * p)
    except Exception as error:  # ARPACK's own error types
        raise ValueError(f"component {label}: the Lanczos solver did not converge ({error})") from None
    return _fix_sign(vt[0]), float(singular[0])


# ---------------------------------------------------------------------- the procedures
def fit_components(X, *, guides, n_components, degree, covariance, label):
    """Run the sequential procedure on ``X`` (n_frames, n_vars); see the module docstring.

    guides : None (plain) or a list of n_components integer column arrays.
    covariance : one of COVARIANCE_CHOICES.
    label : callable giving a component's name for error messages.
    """
    keep = covariance is True or (covariance == "auto" and X.shape[1] <= MAX_COVARIANCE_VARS)
    if guides is None and not keep:
        # The Lanczos solver's own products run faster on every BLAS thread.
        return _fit_components(X, guides, n_components, degree, keep, label)
    with _lanes.active():
        return _fit_components(X, guides, n_components, degree, keep, label)


def _fit_components(X, guides, n_components, degree, covariance, label):
    p = X.shape[1]
    if guides is not None:
        largest = max(columns.size for columns in guides)
        if degree == 1 and covariance and largest > MAX_GUIDE_SHARE * p:
            return _fit_linear_covariance(X, guides, n_components, label)
        return _fit_guided(X, guides, n_components, degree, label)
    if degree == 1 and covariance:
        return _fit_linear_covariance(X, None, n_components, label)
    return _fit_plain(X, n_components, degree, covariance, label)


def _first_pass_checked(X, *, covariance):
    mean, total, cross = _first_pass(X, covariance=covariance)
    if total <= 0.0:
        raise no_data_variance_error()
    return mean, total, cross


def _fit_guided(X, guides, n_components, degree, label):
    """Guided models: every component on its guide columns in memory, then one pass for all coefficients.

    With the bases Q_j as rows and their Gram matrix, ``M_j = Q_j R_j = Q_j X0 -
    sum_{i<j} (Q_j Q_i^T) M_i``: the same recursion gives a guide's residual
    ``X0[:, G] - sum_j Q_j^T M_j[:, G]`` from its columns and, after the pass
    for ``Q X0``, the projections of all columns.
    """
    n = X.shape[0]
    mean, total, _ = _first_pass_checked(X, covariance=False)
    floor = DEGENERATE_SHARE * total
    m = degree + 1
    bases = np.empty((n_components * m, n))
    gram = np.zeros((n_components * m, n_components * m))
    directions, triangulars = [], []
    stats = np.zeros((4, n_components))
    compiled = _compiled()
    for k in range(n_components):
        fitted = slice(0, k * m)
        # The guide's columns of the residual as rows, from its columns of X alone.
        residual = np.empty((guides[k].size, n))
        compiled.centred_columns(X, guides[k], mean, residual)
        if k:
            projections = _recursive_projections(bases[fitted] @ residual.T, gram, m, k)
            _subtract_product(residual, projections.T, bases[fitted])
        guide_cross = residual @ residual.T
        if float(np.trace(guide_cross)) <= floor:
            raise _no_variance_error(label(k), guides[k])
        direction = _top_eigenvector(guide_cross)
        scores = np.empty(n)
        score_mean, score_std, score_min, score_max = compiled.guide_scores(residual, direction, scores)
        del residual
        _checked_stats(score_mean, score_std, n, floor, label(k))
        rows = slice(k * m, (k + 1) * m)
        triangulars.append(_score_basis(scores, score_mean, score_std, degree, label(k), out=bases[rows]))
        gram[rows, : (k + 1) * m] = bases[rows] @ bases[: (k + 1) * m].T
        gram[fitted, rows] = gram[rows, fitted].T
        directions.append(direction)
        stats[:, k] = score_mean, score_std, score_min, score_max
    projections = _recursive_projections(_project_pass(X, mean, bases), gram, m, n_components)
    coefficients = []
    remaining = np.zeros(n_components)
    left = total
    for k in range(n_components):
        projection = projections[k * m : (k + 1) * m]
        coefficients.append(_solve_upper(triangulars[k], projection))
        left -= float(np.einsum("ij,ij->", projection, projection))
        remaining[k] = left
    return Fitted(mean, total, remaining, directions, coefficients, *stats, routes=("guided",) * n_components)


def _recursive_projections(products, gram, m, count):
    """``M_j = Q_j R_j`` for j < count from ``Q_j X0`` (``products``, (count m) rows), in place."""
    for j in range(1, count):
        rows = slice(j * m, (j + 1) * m)
        products[rows] -= gram[rows, : j * m] @ products[: j * m]
    return products


def _fit_linear_covariance(X, guides, n_components, label):
    """Linear models from the covariance alone, and one final pass for the scores.

    The regression of ``R`` on a score ``s = R[:, G] d`` has ``R^T s = C_R[:, G] d``
    and ``s^T s = d^T C_R[G, G] d``; ``s`` has mean 0 (R has).
    """
    n, p = X.shape
    plain = guides is None
    mean, total, cross = _first_pass_checked(X, covariance=True)
    floor = DEGENERATE_SHARE * total
    directions, coefficients = [], []
    stats = np.zeros((4, n_components))
    remaining = np.zeros(n_components)
    left = total
    root = np.sqrt(n)
    for k in range(n_components):
        columns = None if plain else guides[k]
        if plain:
            # Deflating C by its top eigenpair leaves the others: the next direction
            # is the next eigenvector, so one decomposition gives them all, and C is
            # never updated: C_k d = C d - sum_{j<k} slope_j (slope_j . d).
            if k == 0:
                eigenvectors = [_fix_sign(vector) for vector in _top_eigenvectors(cross, n_components).T]
                products = cross @ np.column_stack(eigenvectors)
                slopes = np.empty((n_components, p))
            if left <= floor:
                raise _no_variance_error(label(k), columns)
            direction = eigenvectors[k]
            along = products[:, k] - slopes[:k].T @ (slopes[:k] @ direction)
            score_squares = float(direction @ along)
        else:
            block = cross[np.ix_(columns, columns)]
            if float(np.trace(block)) <= floor:
                raise _no_variance_error(label(k), columns)
            direction = _top_eigenvector(block)
            along = cross[:, columns] @ direction
            score_squares = float(direction @ along[columns])
        score_std = np.sqrt(score_squares / n)
        if score_std <= np.sqrt(floor / n):
            raise score_variance_error(label(k))
        # Basis [1, z] with z = s / std is orthogonal with norms sqrt(n): Q = P / sqrt(n), T = sqrt(n) I.
        slope = along / (score_std * root)
        coefficient = np.zeros((2, p))
        coefficient[1] = slope / root
        coefficients.append(coefficient)
        left -= float(slope @ slope)
        if plain:
            slopes[k] = slope
        else:
            cross -= np.outer(slope, slope)
        directions.append(direction)
        stats[:2, k] = 0.0, score_std
        remaining[k] = left
    # The range of the scores, as transform computes them, in one final pass.
    all_columns = [np.arange(p)] * n_components if plain else guides
    stats[2], stats[3] = linear_score_ranges(X, mean, all_columns, directions, coefficients, stats[0], stats[1])
    return Fitted(mean, total, remaining, directions, coefficients, *stats, routes=("covariance",) * n_components)


def _fit_plain(X, n_components, degree, covariance, label):
    """Plain models by passes: per component a direction, then one pass for the score and its regression.

    In the basis F of the pass, ``F R`` has row 0 ``1^T R = 0`` (R has mean 0)
    and, with the covariance kept, row 1 ``s^T R / sd = d^T C / sd``; the pass
    computes the other rows.
    """
    n, p = X.shape
    m = degree + 1
    mean, total, cross = _first_pass_checked(X, covariance=covariance)
    floor = DEGENERATE_SHARE * total
    residual = _Residual(X, mean, n_components * m)
    directions, coefficients, routes = [], [], []
    stats = np.zeros((4, n_components))
    remaining = np.zeros(n_components)
    left = total
    first = 2 if covariance else 1
    for k in range(n_components):
        if left <= floor:
            raise _no_variance_error(label(k), None)
        if covariance:
            direction = _top_eigenvector(cross)
            along = cross @ direction
            scale = np.sqrt(max(float(direction @ along), 0.0) / n)
        else:
            direction, singular = _lanczos_direction(residual, n, p, label(k))
            scale = singular / np.sqrt(n)
        if scale <= np.sqrt(floor / n):
            raise score_variance_error(label(k))
        # The Hermite rows F go where the component's basis will be kept.
        hermite = residual.bases[residual.size : residual.size + m]
        scores, product, (score_sum, score_squares, score_min, score_max), gram = _score_pass(
            X, mean, direction, residual, scale, first, hermite
        )
        # The score has mean 0 up to rounding (R has), so its moments about 0 lose nothing.
        score_mean = score_sum / n
        score_std = np.sqrt(max(score_squares / n - score_mean**2, 0.0))
        _checked_stats(score_mean, score_std, n, floor, label(k))
        # F R, row 0 and (with C) row 1 known.
        basis_residual = np.empty((m, p))
        basis_residual[0] = 0.0
        if covariance:
            basis_residual[1] = along / scale
        basis_residual[first:] = product
        del product
        compiled = _compiled()
        # F = U^T Q with U from the Gram matrix: Q R = U^-T F R, F is kept as the basis.
        status, triangular, projection, coefficient, weights = compiled.gram_regression(
            gram, basis_residual, scale / score_std, -score_mean / score_std, GRAM_CONDITION_LIMIT, RANK_TOLERANCE
        )
        route = "gram"
        if status:
            route = "orthonormalised"
            # Q from the QR of F = T_F^T Q, in place, and kept as the basis; then P = T^T Q
            # with T = Q P^T, and Q R = T_F^-T F R unless cond(T_F) is too large for it.
            status, triangular, projection, coefficient = compiled.basis_regression(
                hermite, scores, score_mean, score_std, basis_residual, BASIS_CONDITION_LIMIT, RANK_TOLERANCE
            )
            if status == 1:
                raise _rank_error(label(k), degree)
            if status == 2:
                route = "second pass"
                projection = residual.project(hermite)
                coefficient = _solve_upper(triangular, projection)
            weights = projection
        coefficients.append(coefficient)
        left -= float(np.einsum("ij,ij->", projection, projection))
        if cross is not None:
            cross -= projection.T @ projection
        residual.add(m, weights)
        routes.append(route)
        directions.append(direction)
        stats[:, k] = score_mean, score_std, score_min, score_max
        remaining[k] = left
    return Fitted(mean, total, remaining, directions, coefficients, *stats, routes=tuple(routes))


# ---------------------------------------------------------------------- score ranges
def linear_score_ranges(X, mean, guides, directions, coefficients, score_mean, score_std):
    """The minimum and maximum over frames of each sequential score of a linear model, in one
    pass: ``s_k = X0[:, G_k] d_k - sum_{j<k} P_j(s_j) B_j[:, G_k] d_k``.

    The recursion is affine, ``S = S0 - S A - 1 c^T`` with A strictly upper
    triangular, so ``S = (X0 E - 1 c^T) (I + A)^-1`` is folded into the pass,
    which keeps each frame's scores only as long as it takes to compare them.
    """
    n_components = len(directions)
    embedded = np.zeros((X.shape[1], n_components))
    unit = np.eye(n_components)
    constant = np.zeros(n_components)
    for k, (columns, direction) in enumerate(zip(guides, directions)):
        embedded[columns, k] = direction
        # What component k's line w0 + w1 (s_k - mean_k) / std_k takes from each later score.
        weights = np.array([coefficients[k][:, guides[later]] @ directions[later] for later in range(k + 1, n_components)]).T
        if weights.size:
            unit[k, k + 1 :] = weights[1] / score_std[k]
            constant[k + 1 :] += weights[0] - weights[1] * score_mean[k] / score_std[k]
    # S (I + A) = X0 E - 1 c^T, with I + A unit upper triangular.
    inverse = _solve_upper(unit, np.eye(n_components))
    rows = np.ascontiguousarray((embedded @ inverse).T)
    return _compiled().score_ranges(X, rows, rows @ mean + constant @ inverse)
