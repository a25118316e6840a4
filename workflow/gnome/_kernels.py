"""Compiled loops of the fitting engine, where numpy would read the data more than once,
hand blocks to Python threads, or spend more time dispatching small operations than
computing them.

Passes over X:

- :func:`shifted_moments`: the column sums and sums of squares of X about a
  frame, from one read (numpy needs a centred copy of each block first).
- :func:`covariance_moments`, :func:`project_rows`: the covariance (dsyrk per
  centred block) and products with a few rows (dgemm per block), the blocks
  dealt to two lanes on numba's threads.
- :func:`score_products` and :func:`score_products_in_cache`: a plain
  polynomial component's score and the products of its polynomials with X,
  fused frame by frame for X read from memory, or by chunks multiplied with
  dgemm for X that stays in cache; with them, the Gram matrix of those
  polynomials and their products with the earlier components' bases.
- :func:`score_ranges`: the range of a linear model's scores, which are
  never stored.

Per component, a few dozen short loops that would cost numpy a call each:
:func:`centred_columns` and :func:`guide_scores` for a guide,
:func:`gram_regression` for a plain polynomial component's least squares from
its pass, and, where its Gram matrix is ill-conditioned, :func:`power_rows`,
:func:`orthonormal_rows`, :func:`monomial_triangular` and
:func:`basis_regression`.

Passes cut the frames into fixed chunks (or blocks dealt to lanes, block i to
lane i % lanes), each summed on its own and added in order, so the result does
not depend on the number of threads.  No loop allows the compiler to reorder
its sums or to fuse a multiplication into an addition (numba's ``fastmath``):
with that freedom the order of additions was the compiler's choice, so the same
fit gave other last digits on a first run (compiling) than from the cache, and
on CPUs with other vector widths or ``NUMBA_CPU_NAME=generic``.  Dot products
keep four running sums in a fixed order instead (:func:`_dot`).  BLAS is
scipy's, called by symbol; its kernels are picked per CPU (docs/reproducibility.md).

Only the compiled engine (:mod:`gnome._engine`) imports this module, and only when
its first loop runs, so a fit by the numpy engine never loads numba.  The loops
stay in one module of some 700 lines: most of them call the BLAS symbols and
the small compiled helpers defined at its top.
"""

from __future__ import annotations

import llvmlite.binding
import numba
import numpy as np
from numba import types
from numba.extending import get_cython_function_address

CHUNK_ROWS = 1024


def _fortran(module, name, arguments):
    """A routine of scipy's BLAS or LAPACK, callable from compiled loops.

    Called by a symbol name registered with LLVM (not a ctypes pointer), so the
    loops that call it can be cached; every argument is a pointer.
    """
    symbol = f"gnome_{name}"
    llvmlite.binding.add_symbol(symbol, get_cython_function_address(f"scipy.linalg.cython_{module}", name))
    return types.ExternalFunction(symbol, types.void(*[types.voidptr] * arguments))


_dsyrk = _fortran("blas", "dsyrk", 10)
_dgemm = _fortran("blas", "dgemm", 13)


@numba.njit(nogil=True, cache=True)
def _add_cross_products(block, rows, out):  # pragma: no cover
    """``out += block[:rows].T @ block[:rows]`` in the upper triangle of ``out`` (C order), by dsyrk."""
    p = block.shape[1]
    # In Fortran order the C-order block is its transpose A (p x rows) and ``out``'s
    # upper triangle is the lower one, so this is C = A A^T + C, lower.
    lower = np.array([ord("L")], dtype=np.uint8)
    plain = np.array([ord("N")], dtype=np.uint8)
    size = np.array([p], dtype=np.int32)
    depth = np.array([rows], dtype=np.int32)
    one = np.array([1.0])
    _dsyrk(lower.ctypes, plain.ctypes, size.ctypes, depth.ctypes, one.ctypes, block.ctypes, size.ctypes, one.ctypes, out.ctypes, size.ctypes)


@numba.njit(nogil=True, cache=True)
def _multiply(m, n, k, a, lda, b, ldb, beta, c, ldc):  # pragma: no cover
    """Fortran-order ``C = A B + beta C`` (C: m x n) by dgemm; a, b, c are arrays whose
    first element starts each matrix."""
    codes = np.array([ord("N"), ord("N")], dtype=np.uint8)
    sizes = np.array([m, n, k, lda, ldb, ldc], dtype=np.int32)
    scalars = np.array([1.0, beta])
    _dgemm(
        codes[0:].ctypes, codes[1:].ctypes, sizes[0:].ctypes, sizes[1:].ctypes, sizes[2:].ctypes,
        scalars[0:].ctypes, a.ctypes, sizes[3:].ctypes, b.ctypes, sizes[4:].ctypes,
        scalars[1:].ctypes, c.ctypes, sizes[5:].ctypes,
    )


@numba.njit(nogil=True, cache=True)
def _float64_rows(X, start, size, buffer):  # pragma: no cover
    """Rows ``start : start + size`` of X copied into the start of ``buffer`` as float64."""
    for i in range(size):
        row = X[start + i]
        out = buffer[i]
        for j in range(row.size):
            out[j] = row[j]


@numba.njit(nogil=True, cache=True)
def _multiply_rows(X, start, buffer, copy, m, n, k, b, ldb, beta, c, ldc):  # pragma: no cover
    """:func:`_multiply` with A the rows of X from ``start`` (lda = n_vars): X itself, or, if
    ``copy``, their float64 copy already in ``buffer``."""
    p = X.shape[1]
    if copy:
        _multiply(m, n, k, buffer, p, b, ldb, beta, c, ldc)
    else:
        _multiply(m, n, k, X[start:], p, b, ldb, beta, c, ldc)


@numba.njit(parallel=True, nogil=True, cache=True)
def project_rows(X, Q, rows, lanes, copy):  # pragma: no cover
    """``Q @ X`` for rows Q (m, n_frames) of float64, shape (m, n_vars), by dgemm per block.

    Blocks of ``rows`` frames go to the lanes as in :func:`covariance_moments`;
    ``copy`` converts each block to float64 first (float32 or strided X).
    """
    n, p = X.shape
    m = Q.shape[0]
    blocks = (n + rows - 1) // rows
    products = np.zeros((lanes, m, p))
    for lane in numba.prange(lanes):
        buffer = np.empty((rows if copy else 0, p))
        for block in range(lane, blocks, lanes):
            start = block * rows
            size = min(n, start + rows) - start
            if copy:
                _float64_rows(X, start, size, buffer)
            # In Fortran order: P^T (p x m) += B^T (p x size) Q_block^T (size x m).
            _multiply_rows(X, start, buffer, copy, p, m, size, Q[:, start:], n, 1.0, products[lane], p)
    total = np.zeros((m, p))
    for lane in range(lanes):
        total += products[lane]
    return total


@numba.njit(parallel=True, nogil=True, cache=True)
def covariance_moments(X, shift, rows, lanes):  # pragma: no cover
    """Column sums and cross-products of ``X - shift`` (shift: one frame), in float64.

    Blocks of ``rows`` frames go to ``lanes`` lanes (block i to lane i % lanes),
    each centring its blocks in its own buffer and adding their cross-products
    in order; the lanes run at once on as many threads as numba has.
    """
    n, p = X.shape
    blocks = (n + rows - 1) // rows
    sums = np.zeros((lanes, p))
    cross = np.zeros((lanes, p, p))
    for lane in numba.prange(lanes):
        buffer = np.empty((rows, p))
        # Local, so that the lanes' sums share no cache line.
        lane_sums = np.zeros(p)
        for block in range(lane, blocks, lanes):
            start = block * rows
            size = min(n, start + rows) - start
            for i in range(size):
                row = X[start + i]
                out = buffer[i]
                for j in range(p):
                    out[j] = row[j] - shift[j]
                    lane_sums[j] += out[j]
            _add_cross_products(buffer, size, cross[lane])
        sums[lane] = lane_sums
    total_sums = np.zeros(p)
    total = np.zeros((p, p))
    for lane in range(lanes):
        total_sums += sums[lane]
        total += cross[lane]
    for a in range(p):
        for b in range(a + 1, p):
            total[b, a] = total[a, b]
    return total_sums, total


@numba.njit(parallel=True, nogil=True, cache=True)
def shifted_moments(X, shift):  # pragma: no cover
    """Column sums and column sums of squares of ``X - shift`` (shift: one frame), in float64."""
    n, p = X.shape
    chunks = (n + CHUNK_ROWS - 1) // CHUNK_ROWS
    sums = np.zeros((chunks, p))
    squares = np.zeros((chunks, p))
    for chunk in numba.prange(chunks):
        # Local, so that chunks on different threads share no cache line.
        chunk_sums = np.zeros(p)
        chunk_squares = np.zeros(p)
        for i in range(chunk * CHUNK_ROWS, min(n, (chunk + 1) * CHUNK_ROWS)):
            row = X[i]
            for j in range(p):
                value = row[j] - shift[j]
                chunk_sums[j] += value
                chunk_squares[j] += value * value
        sums[chunk] = chunk_sums
        squares[chunk] = chunk_squares
    total_sums = np.zeros(p)
    total_squares = np.zeros(p)
    for chunk in range(chunks):
        total_sums += sums[chunk]
        total_squares += squares[chunk]
    return total_sums, total_squares


@numba.njit(nogil=True, cache=True)
def _dot(a, b):  # pragma: no cover
    """``a @ b`` in a fixed order: four running sums (elements i % 4), added pairwise at the end.

    Written out, so the compiler may run the four sums in one vector register
    but never reorders them: the result is the same on any CPU.
    """
    n = a.size
    body = n - n % 4
    sum0 = sum1 = sum2 = sum3 = 0.0
    for i in range(0, body, 4):
        sum0 += a[i] * b[i]
        sum1 += a[i + 1] * b[i + 1]
        sum2 += a[i + 2] * b[i + 2]
        sum3 += a[i + 3] * b[i + 3]
    for i in range(body, n):
        sum0 += a[i] * b[i]
    return (sum0 + sum1) + (sum2 + sum3)


@numba.njit(nogil=True, cache=True)
def _hermite_values(z, roots, value):  # pragma: no cover
    """Fill ``value`` with the normalized Hermite polynomials h_0 .. h_(size-1) of z:
    h_0 = 1, h_1 = z, h_{k+1} = (z h_k - sqrt(k) h_{k-1}) / sqrt(k + 1)."""
    size = value.size
    value[0] = 1.0
    if size > 1:
        value[1] = z
    for k in range(1, size - 1):
        value[k + 1] = (z * value[k] - roots[k] * value[k - 1]) / roots[k + 1]


@numba.njit(nogil=True, cache=True)
def _fitted_offsets(fitted, weights, start, out):  # pragma: no cover
    """``out = weights @ fitted[:, start : start + out.size]``: what the earlier components
    take from the scores of a chunk's frames."""
    out[:] = 0.0
    for r in range(fitted.shape[0]):
        weight = weights[r]
        row = fitted[r, start:]
        for i in range(out.size):
            out[i] += weight * row[i]


@numba.njit(nogil=True, cache=True)
def _chunk_gram(hermite, fitted, first, start, stop, gram, cross):  # pragma: no cover
    """A chunk's share of the Gram matrix ``F F^T`` (upper triangle) and of ``F[first:] @ fitted^T``."""
    size = hermite.shape[0]
    for a in range(size):
        values = hermite[a, start:stop]
        for b in range(a, size):
            gram[a, b] = _dot(values, hermite[b, start:stop])
        if a >= first:
            for r in range(fitted.shape[0]):
                cross[a - first, r] = _dot(values, fitted[r, start:stop])


# Frames are taken four at a time: their dot products share the loads of the
# direction, and each accumulator of the products is loaded and stored once per
# four frames instead of once per frame.
FRAMES_AT_ONCE = 4


@numba.njit(parallel=True, nogil=True, cache=True)
def score_products(X, mean, constant, direction, fitted, weights, inverse_scale, first, hermite, scores):  # pragma: no cover
    """One pass of a plain polynomial component.

    Fills ``scores`` with ``X d - constant - weights @ fitted`` and ``hermite``
    (m, n_frames) with the normalized Hermite rows F of ``scores *
    inverse_scale``; returns ``F[first:] @ (X - mean)``, the scores' sum, sum of
    squares, minimum and maximum, the Gram matrix ``F F^T`` (upper triangle) and
    ``F[first:] @ fitted^T``.  ``fitted`` holds the basis rows of the earlier
    components (none for the first).  X may be float32 or float64, and
    everything is summed in float64.
    """
    n, p = X.shape
    size = hermite.shape[0]
    rows = size - first
    chunks = (n + CHUNK_ROWS - 1) // CHUNK_ROWS
    partial, moments, grams, crosses, roots = _chunk_sums(chunks, hermite, first, p, fitted)
    for chunk in numba.prange(chunks):
        # Everything written per frame is local to the chunk: neighbouring chunks on
        # other threads would otherwise share its cache lines.
        total = partial[chunk]
        values = np.empty((FRAMES_AT_ONCE, size))
        dots = np.empty(FRAMES_AT_ONCE)
        stop = min(n, (chunk + 1) * CHUNK_ROWS)
        shifts = np.empty(stop - chunk * CHUNK_ROWS)
        _fitted_offsets(fitted, weights, chunk * CHUNK_ROWS, shifts)
        score_sum = 0.0
        score_squares = 0.0
        low = np.inf
        high = -np.inf
        for start in range(chunk * CHUNK_ROWS, stop, FRAMES_AT_ONCE):
            count = min(FRAMES_AT_ONCE, stop - start)
            if count == FRAMES_AT_ONCE:
                row0, row1, row2, row3 = X[start], X[start + 1], X[start + 2], X[start + 3]
                dot0 = dot1 = dot2 = dot3 = 0.0
                for j in range(p):
                    weight = direction[j]
                    dot0 += row0[j] * weight
                    dot1 += row1[j] * weight
                    dot2 += row2[j] * weight
                    dot3 += row3[j] * weight
                dots[0], dots[1], dots[2], dots[3] = dot0, dot1, dot2, dot3
            else:
                for frame in range(count):
                    row = X[start + frame]
                    dot = 0.0
                    for j in range(p):
                        dot += row[j] * direction[j]
                    dots[frame] = dot
            for frame in range(count):
                i = start + frame
                score = dots[frame] - constant - shifts[i - chunk * CHUNK_ROWS]
                scores[i] = score
                score_sum += score
                score_squares += score * score
                low = min(low, score)
                high = max(high, score)
                value = values[frame]
                _hermite_values(score * inverse_scale, roots, value)
                for k in range(size):
                    hermite[k, i] = value[k]
            if count == FRAMES_AT_ONCE:
                for k in range(rows):
                    weight0, weight1 = values[0, first + k], values[1, first + k]
                    weight2, weight3 = values[2, first + k], values[3, first + k]
                    out = total[k]
                    for j in range(p):
                        out[j] += weight0 * row0[j] + weight1 * row1[j] + weight2 * row2[j] + weight3 * row3[j]
            else:
                for frame in range(count):
                    row = X[start + frame]
                    for k in range(rows):
                        weight = values[frame, first + k]
                        out = total[k]
                        for j in range(p):
                            out[j] += weight * row[j]
        moments[chunk, 0] = score_sum
        moments[chunk, 1] = score_squares
        moments[chunk, 2] = low
        moments[chunk, 3] = high
        _chunk_gram(hermite, fitted, first, chunk * CHUNK_ROWS, stop, grams[chunk], crosses[chunk])
    return _chunk_totals(partial, moments, grams, crosses, mean, first)


@numba.njit(nogil=True, cache=True)
def _chunk_sums(chunks, hermite, first, p, fitted):  # pragma: no cover
    """Zeroed per-chunk sums of a polynomial pass (products, score moments, Gram matrices, products
    with the earlier bases) and the square roots its Hermite recursion uses."""
    size = hermite.shape[0]
    rows = size - first
    roots = np.sqrt(np.arange(size).astype(np.float64))
    return (
        np.zeros((chunks, rows, p)),
        np.zeros((chunks, 4)),
        np.zeros((chunks, size, size)),
        np.zeros((chunks, rows, fitted.shape[0])),
        roots,
    )


@numba.njit(nogil=True, cache=True)
def _chunk_totals(partial, moments, grams, crosses, mean, first):  # pragma: no cover
    """The sums of a polynomial pass's chunks, added in chunk order; the products centred."""
    chunks, rows, p = partial.shape
    product = np.zeros((rows, p))
    gram = np.zeros(grams.shape[1:])
    cross = np.zeros(crosses.shape[1:])
    summary = np.array([0.0, 0.0, np.inf, -np.inf])
    for chunk in range(chunks):
        product += partial[chunk]
        gram += grams[chunk]
        cross += crosses[chunk]
        summary[0] += moments[chunk, 0]
        summary[1] += moments[chunk, 1]
        summary[2] = min(summary[2], moments[chunk, 2])
        summary[3] = max(summary[3], moments[chunk, 3])
    # F (X - mean) = F X - (F 1) mean^T: linear in X, so centring last loses little.
    # Row 0 of F is 1, so F 1 is row 0 of the Gram matrix.
    for k in range(rows):
        product[k] -= gram[0, first + k] * mean
    return product, summary, gram, cross


@numba.njit(parallel=True, nogil=True, cache=True)
def score_products_in_cache(X, mean, constant, direction, fitted, weights, inverse_scale, first, hermite, scores, chunk_rows, copy):  # pragma: no cover
    """:func:`score_products` for an X that stays in cache from one pass to the next.

    Each chunk is read twice: once for its scores and Hermite rows, then by
    dgemm for their products, which costs less than the fused loop's per-frame
    updates when the chunk comes from cache rather than memory.  Chunks have
    ``chunk_rows`` frames; ``copy`` converts each to float64 for dgemm (float32
    or strided X).
    """
    n, p = X.shape
    size = hermite.shape[0]
    rows = size - first
    chunks = (n + chunk_rows - 1) // chunk_rows
    partial, moments, grams, crosses, roots = _chunk_sums(chunks, hermite, first, p, fitted)
    for chunk in numba.prange(chunks):
        start = chunk * chunk_rows
        stop = min(n, start + chunk_rows)
        buffer = np.empty((chunk_rows if copy else 0, p))
        value = np.empty(size)
        shifts = np.empty(stop - start)
        _fitted_offsets(fitted, weights, start, shifts)
        score_sum = 0.0
        score_squares = 0.0
        low = np.inf
        high = -np.inf
        for i in range(start, stop):
            row = X[i]
            score = _dot(row, direction)
            if copy:
                out = buffer[i - start]
                for j in range(p):
                    out[j] = row[j]
            score -= constant + shifts[i - start]
            scores[i] = score
            score_sum += score
            score_squares += score * score
            low = min(low, score)
            high = max(high, score)
            _hermite_values(score * inverse_scale, roots, value)
            for k in range(size):
                hermite[k, i] = value[k]
        moments[chunk, 0] = score_sum
        moments[chunk, 1] = score_squares
        moments[chunk, 2] = low
        moments[chunk, 3] = high
        _chunk_gram(hermite, fitted, first, start, stop, grams[chunk], crosses[chunk])
        # In Fortran order: partial^T (p x rows) = B^T (p x count) F_chunk^T (count x rows).
        _multiply_rows(X, start, buffer, copy, p, rows, stop - start, hermite[first:, start:], n, 0.0, partial[chunk], p)
    return _chunk_totals(partial, moments, grams, crosses, mean, first)


@numba.njit(parallel=True, nogil=True, cache=True)
def score_ranges(X, rows, constant):  # pragma: no cover
    """The minimum and maximum over frames of each column of ``X @ rows.T - constant``
    (rows: (m, n_vars) of float64), the scores never stored.

    Frames are taken two at a time, so each row's values are loaded once for both.
    """
    n, p = X.shape
    m = rows.shape[0]
    chunks = (n + CHUNK_ROWS - 1) // CHUNK_ROWS
    lows = np.empty((chunks, m))
    highs = np.empty((chunks, m))
    for chunk in numba.prange(chunks):
        low = np.full(m, np.inf)
        high = np.full(m, -np.inf)
        stop = min(n, (chunk + 1) * CHUNK_ROWS)
        for start in range(chunk * CHUNK_ROWS, stop, 2):
            row0 = X[start]
            row1 = X[start + 1 if start + 1 < stop else start]
            for k in range(m):
                weights = rows[k]
                dot0 = 0.0
                dot1 = 0.0
                for j in range(p):
                    dot0 += row0[j] * weights[j]
                    dot1 += row1[j] * weights[j]
                dot0 -= constant[k]
                dot1 -= constant[k]
                low[k] = min(low[k], dot0, dot1)
                high[k] = max(high[k], dot0, dot1)
        lows[chunk] = low
        highs[chunk] = high
    low = np.full(m, np.inf)
    high = np.full(m, -np.inf)
    for chunk in range(chunks):
        for k in range(m):
            low[k] = min(low[k], lows[chunk, k])
            high[k] = max(high[k], highs[chunk, k])
    return low, high


@numba.njit(nogil=True, cache=True, error_model="numpy")
def orthonormal_rows(Q):  # pragma: no cover
    """Classical Gram-Schmidt with one reorthogonalisation of the rows of ``Q`` (m, n), in
    place; returns the upper triangular ``T`` (m, m) with ``rows = T^T Q``.

    A row dependent on the earlier ones leaves a diagonal of rounding size, or
    zero and rows of NaN (checked by the caller).
    """
    m, n = Q.shape
    T = np.zeros((m, m))
    weights = np.empty(m)
    for j in range(m):
        vector = Q[j]
        for _ in range(2 if j else 0):
            for r in range(j):
                weights[r] = _dot(Q[r], vector)
                T[r, j] += weights[r]
            for r in range(j):
                row = Q[r]
                weight = weights[r]
                for i in range(n):
                    vector[i] -= weight * row[i]
        norm = np.sqrt(_dot(vector, vector))
        T[j, j] = norm
        inverse = 1.0 / norm
        for i in range(n):
            vector[i] *= inverse
    return T


@numba.njit(nogil=True, cache=True)
def monomial_triangular(Q, scores, score_mean, score_std):  # pragma: no cover
    """``T = Q P^T`` (upper triangle) for the monomial rows ``P = [1, z, ..., z**(m-1)]`` of
    ``z = (scores - score_mean) / score_std``, for orthonormal rows ``Q`` (m, n) spanning them."""
    m, n = Q.shape
    T = np.zeros((m, m))
    z = (scores - score_mean) / score_std
    power = np.ones(n)
    for j in range(m):
        for r in range(j + 1):
            T[r, j] = _dot(Q[r], power)
        if j + 1 < m:
            for i in range(n):
                power[i] *= z[i]
    return T


@numba.njit(nogil=True, cache=True)
def solve_upper(triangular, right, transposed):  # pragma: no cover
    """``triangular^-1 @ right``, or ``triangular^-T @ right`` if ``transposed``, for an upper
    triangular matrix, by substitution (right: (m, k))."""
    size = triangular.shape[0]
    out = np.empty_like(right)
    for step in range(size):
        i = step if transposed else size - 1 - step
        row = right[i].copy()
        if transposed:
            for j in range(i):
                row -= triangular[j, i] * out[j]
        else:
            for j in range(i + 1, size):
                row -= triangular[i, j] * out[j]
        out[i] = row / triangular[i, i]
    return out


@numba.njit(nogil=True, cache=True)
def condition(matrix):  # pragma: no cover
    """The 2-norm condition number of a small square matrix (ratio of its extreme singular values)."""
    singular = np.linalg.svd(matrix)[1]
    return singular[0] / singular[-1]


@numba.njit(nogil=True, cache=True)
def is_full_rank(triangular, tolerance):  # pragma: no cover
    """Whether a triangular matrix is finite with every diagonal entry above ``tolerance``
    times the largest."""
    diagonal = np.abs(np.diag(triangular))
    return np.all(np.isfinite(triangular)) and np.all(diagonal > tolerance * diagonal.max())


@numba.njit(nogil=True, cache=True)
def basis_regression(hermite, scores, score_mean, score_std, basis_residual, limit, tolerance):  # pragma: no cover
    """The least squares of a plain polynomial component after its pass, in one call, where
    the Gram matrix of its basis is too ill-conditioned for :func:`gram_regression`.

    ``hermite`` holds the pass's Hermite rows F (replaced by their orthonormal
    rows Q, F = T_F^T Q) and ``basis_residual`` their products with the residual,
    F R.  Returns a status, T (Q P^T for the monomial rows P of the standardized
    score), the projection Q R = T_F^-T F R and the coefficients T^-1 Q R.
    Status 1: the basis is rank deficient; 2: cond(T_F) exceeds ``limit``, so
    Q R must come from a second pass (projection and coefficients are zeros).
    """
    hermite_triangular = orthonormal_rows(hermite)
    empty = np.zeros_like(basis_residual)
    if not is_full_rank(hermite_triangular, tolerance):
        return 1, hermite_triangular, empty, empty
    triangular = monomial_triangular(hermite, scores, score_mean, score_std)
    if not is_full_rank(triangular, tolerance):
        return 1, triangular, empty, empty
    if condition(hermite_triangular) > limit:
        return 2, triangular, empty, empty
    projection = solve_upper(hermite_triangular, basis_residual, True)
    return 0, triangular, projection, solve_upper(triangular, projection, False)


@numba.njit(nogil=True, cache=True)
def _upper_cholesky(gram):  # pragma: no cover
    """Upper triangular U with ``U^T U = gram`` (upper triangle read); zeros from the first
    pivot that is not positive."""
    m = gram.shape[0]
    U = np.zeros((m, m))
    for j in range(m):
        pivot = gram[j, j]
        for r in range(j):
            pivot -= U[r, j] * U[r, j]
        if not pivot > 0.0:
            return U, False
        U[j, j] = np.sqrt(pivot)
        for c in range(j + 1, m):
            value = gram[j, c]
            for r in range(j):
                value -= U[r, j] * U[r, c]
            U[j, c] = value / U[j, j]
    return U, True


@numba.njit(nogil=True, cache=True)
def hermite_monomials(m, slope, intercept):  # pragma: no cover
    """Lower triangular A (m, m) with ``(slope y + intercept)**j = sum_k A[j, k] h_k(y)`` for the
    normalized Hermite polynomials h_k, from ``y h_k = sqrt(k + 1) h_{k+1} + sqrt(k) h_{k-1}``."""
    A = np.zeros((m, m))
    A[0, 0] = 1.0
    for j in range(1, m):
        for k in range(j):
            # slope * y * (A[j-1, k] h_k) + intercept * A[j-1, k] h_k
            A[j, k + 1] += slope * np.sqrt(k + 1.0) * A[j - 1, k]
            if k:
                A[j, k - 1] += slope * np.sqrt(float(k)) * A[j - 1, k]
            A[j, k] += intercept * A[j - 1, k]
    return A


@numba.njit(nogil=True, cache=True)
def gram_regression(gram, basis_residual, slope, intercept, limit, tolerance):  # pragma: no cover
    """The least squares of a plain polynomial component from its pass alone.

    The pass gives the Gram matrix ``F F^T`` of its Hermite rows F and their
    products with the residual, F R.  With ``F = U^T Q`` (U the Cholesky factor
    of the Gram matrix, Q orthonormal rows that are never formed), ``Q R = U^-T F R``;
    the monomial rows P of the standardized score ``z = slope y + intercept``
    (y the Hermite argument) are ``P = A F``, so ``T = Q P^T = U A^T``.  Returns
    a status, T, the projection Q R, the coefficients ``T^-1 Q R`` and the
    weights ``U^-1 Q R`` with ``F^T (U^-1 Q R) = Q^T Q R``, what the component
    takes from the residual.  Status 2: the Gram matrix is not positive definite
    or cond(U) exceeds ``limit`` (its rounding is squared), so the caller
    orthonormalises F instead (the other arrays are zeros).
    """
    U, positive = _upper_cholesky(gram)
    empty = np.zeros_like(basis_residual)
    if not positive or not np.all(np.isfinite(U)) or condition(U) > limit:
        return 2, U, empty, empty, empty
    triangular = U @ hermite_monomials(gram.shape[0], slope, intercept).T
    if not is_full_rank(triangular, tolerance):
        return 2, triangular, empty, empty, empty
    projection = solve_upper(U, basis_residual, True)
    coefficient = solve_upper(triangular, projection, False)
    return 0, triangular, projection, coefficient, solve_upper(U, projection, False)


@numba.njit(nogil=True, cache=True)
def centred_columns(X, columns, mean, out):  # pragma: no cover
    """Fill ``out`` (g, n_frames) with the columns ``X[:, columns] - mean[columns]`` as rows."""
    for c in range(columns.size):
        column = columns[c]
        centre = mean[column]
        row = out[c]
        for i in range(row.size):
            row[i] = X[i, column] - centre


@numba.njit(nogil=True, cache=True, error_model="numpy")
def guide_scores(residual, direction, out):  # pragma: no cover
    """Fill ``out`` with ``direction @ residual`` (residual as rows, (g, n)); return its mean,
    standard deviation, minimum and maximum."""
    g, n = residual.shape
    out[:] = 0.0
    for c in range(g):
        weight = direction[c]
        column = residual[c]
        for i in range(n):
            out[i] += weight * column[i]
    score_mean = np.sum(out) / n
    squares = 0.0
    for i in range(n):
        squares += (out[i] - score_mean) ** 2
    return score_mean, np.sqrt(squares / n), np.min(out), np.max(out)


@numba.njit(nogil=True, cache=True, error_model="numpy")
def power_rows(scores, score_mean, score_std, out):  # pragma: no cover
    """Fill ``out`` (m, n) with ``[1, z, ..., z**(m-1)]`` of ``z = (scores - score_mean) / score_std``."""
    m, n = out.shape
    for i in range(n):
        z = (scores[i] - score_mean) / score_std
        power = 1.0
        for j in range(m):
            out[j, i] = power
            power *= z
