"""Fit time and memory of the four models against scikit-learn's PCA, measured side by side.

For each size it prints the median fit time (of --repeats runs) of plain-linear,
guided-linear, plain-cubic and guided-cubic (6 components) as a ratio to
``sklearn.decomposition.PCA(n_components=6, svd_solver="covariance_eigh").fit(X)``
timed in the same run, and the peak memory each fit allocates beyond X, as a
multiple of X's size (numpy's allocations, traced by tracemalloc). It also times one
read of X (``X @ v``), the least that a pass over the data can cost.

    python benchmarks/fit_scaling.py                 # every size of the study's table
    python benchmarks/fit_scaling.py --sizes 5743x81 50000x150 --repeats 3
    python benchmarks/fit_scaling.py --dtype float32

The dense-mesh size (20000 x 15000) is not compared with scikit-learn's
covariance solver by default (it forms a 15000 x 15000 matrix, which is what
the models avoid there); --dense-reference adds it.
"""

from __future__ import annotations

import argparse
import gc
import platform
import statistics
import time
import tracemalloc

import numpy as np

from gnome import Model

SIZES = ["5743x81", "50000x150", "200000x300", "1000000x300", "20000x15000"]
DENSE_VARS = 5000
N_COMPONENTS = 6


def make_data(n_frames, n_vars, dtype, seed=0):
    """Marker-like data: 8 latent articulators, a quadratic and a cubic effect, noise, far from 0."""
    rng = np.random.default_rng(seed)
    latent = rng.normal(size=(n_frames, 8))
    X = np.empty((n_frames, n_vars), dtype=dtype)
    mixing = rng.normal(size=(8, n_vars))
    curved = rng.normal(size=(2, n_vars))
    offset = rng.uniform(-100, 100, size=n_vars) + 1600.0
    rows = max(1, (1 << 22) // n_vars)
    for start in range(0, n_frames, rows):
        part = latent[start : start + rows]
        block = part @ mixing + np.column_stack([part[:, 0] ** 2, part[:, 1] ** 3]) @ curved
        block += 0.1 * rng.normal(size=block.shape) + offset
        X[start : start + rows] = block
    return X


def guides_for(n_vars):
    """Six guides of a few markers (3 columns each), as the study's guide sets."""
    rng = np.random.default_rng(1)
    markers = rng.choice(n_vars // 3, size=(N_COMPONENTS, 3), replace=False)
    return [np.sort((markers[k][:, None] * 3 + np.arange(3)).ravel()) for k in range(N_COMPONENTS)]


def measure(fit, X, repeats):
    """Median wall time of ``fit(X)`` and its peak traced allocation as a multiple of X.nbytes.

    Repeated timings follow one untimed run, which loads code and wakes the BLAS threads.
    """
    if repeats > 1:
        fit(X)
    times = []
    for _ in range(repeats):
        gc.collect()
        start = time.perf_counter()
        fit(X)
        times.append(time.perf_counter() - start)
    gc.collect()
    tracemalloc.start()
    fit(X)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    return statistics.median(times), peak / X.nbytes


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--sizes", nargs="+", default=SIZES, help="n_frames x n_vars, e.g. 5743x81")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--dtype", choices=["float64", "float32"], default="float64")
    parser.add_argument("--dense-reference", action="store_true", help="also time sklearn on dense meshes")
    args = parser.parse_args()

    from sklearn.decomposition import PCA
    from threadpoolctl import threadpool_info

    blas = ", ".join(f"{i['internal_api']} {i.get('version')} ({i.get('num_threads')} threads)" for i in threadpool_info())
    print(f"# {platform.node()} {platform.machine()}, numpy {np.__version__}, {blas}")
    print(f"# dtype {args.dtype}, median of {args.repeats}, {N_COMPONENTS} components")
    print(f"{'size':>13} {'model':>14} {'seconds':>9} {'x sklearn':>10} {'memory x X':>11}")
    for size in args.sizes:
        n_frames, n_vars = (int(v) for v in size.lower().split("x"))
        X = make_data(n_frames, n_vars, np.dtype(args.dtype))
        dense = n_vars > DENSE_VARS
        repeats = 1 if dense else args.repeats
        reference = None
        if not dense or args.dense_reference:
            reference, reference_memory = measure(
                lambda data: PCA(n_components=N_COMPONENTS, svd_solver="covariance_eigh").fit(data), X, repeats
            )
            print(f"{size:>13} {'sklearn PCA':>14} {reference:9.3f} {1.0:10.2f} {reference_memory:11.2f}")
            # One read of X from memory (a matrix-vector product): a polynomial component costs
            # at least one, as does the range of the linear scores.
            vector = np.ones(n_vars, dtype=X.dtype)
            one_pass, _ = measure(lambda data: data @ vector, X, repeats)
            print(f"{size:>13} {'one pass (X@v)':>14} {one_pass:9.3f} {one_pass / reference:10.2f} {'-':>11}")
        guides = guides_for(n_vars)
        for name, degree, guided in [
            ("plain-linear", 1, False),
            ("guided-linear", 1, True),
            ("plain-cubic", 3, False),
            ("guided-cubic", 3, True),
        ]:
            model = lambda: Model(N_COMPONENTS, degree=degree, guides=guides if guided else None)  # noqa: E731
            seconds, memory = measure(lambda data: model().fit(data), X, repeats)
            ratio = f"{seconds / reference:10.2f}" if reference else f"{'-':>10}"
            print(f"{size:>13} {name:>14} {seconds:9.3f} {ratio} {memory:11.2f}", flush=True)
        del X
        gc.collect()


if __name__ == "__main__":
    main()
