"""Compiled loops for the one pass numpy cannot fuse: a plain polynomial component's score and
the products of its polynomials with X, from one read of each frame.

With numpy the pass costs a matrix-vector product and a matrix product with a
few rows per block, which read each block two or three times; here each frame
is read from memory once and its row stays in cache for both.  The frames are
cut into chunks of CHUNK_ROWS, each summed on its own and the chunks added in
order, so the result does not depend on the number of threads.
"""

from __future__ import annotations

import numba
import numpy as np

CHUNK_ROWS = 1024


# Reassociation lets the compiler vectorise the dot product; X is finite (checked
# by the first pass), and the rounding stays that of a dot product.
@numba.njit(parallel=True, nogil=True, cache=True, fastmath={"reassoc", "nsz"})
def score_products(X, constant, direction, offsets, inverse_scale, first, hermite, scores):  # pragma: no cover
    """Fill ``scores`` with ``X d - constant - offsets`` and ``hermite`` with the normalized
    Hermite rows of ``scores * inverse_scale``; return ``hermite[first:] @ X`` and the
    scores' sum, sum of squares, minimum and maximum.

    ``offsets`` is empty when nothing is to be subtracted; X may be float32 or
    float64, and everything is summed in float64.
    """
    n, p = X.shape
    size = hermite.shape[0]
    rows = size - first
    chunks = (n + CHUNK_ROWS - 1) // CHUNK_ROWS
    partial = np.zeros((chunks, rows, p))
    roots = np.sqrt(np.arange(size).astype(np.float64))
    values = np.empty((chunks, size))
    moments = np.zeros((chunks, 4))
    for chunk in numba.prange(chunks):
        total = partial[chunk]
        value = values[chunk]
        moment = moments[chunk]
        moment[2] = np.inf
        moment[3] = -np.inf
        for i in range(chunk * CHUNK_ROWS, min(n, (chunk + 1) * CHUNK_ROWS)):
            row = X[i]
            score = 0.0
            for j in range(p):
                score += row[j] * direction[j]
            score -= constant
            if offsets.size:
                score -= offsets[i]
            scores[i] = score
            moment[0] += score
            moment[1] += score * score
            moment[2] = min(moment[2], score)
            moment[3] = max(moment[3], score)
            z = score * inverse_scale
            value[0] = 1.0
            if size > 1:
                value[1] = z
            # h_0 = 1, h_1 = z, h_{k+1} = (z h_k - sqrt(k) h_{k-1}) / sqrt(k + 1)
            for k in range(1, size - 1):
                value[k + 1] = (z * value[k] - roots[k] * value[k - 1]) / roots[k + 1]
            for k in range(size):
                hermite[k, i] = value[k]
            for k in range(rows):
                weight = value[first + k]
                out = total[k]
                for j in range(p):
                    out[j] += weight * row[j]
    product = np.zeros((rows, p))
    summary = np.array([0.0, 0.0, np.inf, -np.inf])
    for chunk in range(chunks):
        product += partial[chunk]
        summary[0] += moments[chunk, 0]
        summary[1] += moments[chunk, 1]
        summary[2] = min(summary[2], moments[chunk, 2])
        summary[3] = max(summary[3], moments[chunk, 3])
    return product, summary
