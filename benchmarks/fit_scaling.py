"""Fit time and memory of the four models, in process against scikit-learn's PCA, and as whole
processes for both engines (which sets Model's NUMPY_MAX_VALUES), measured side by side.

In process (the default), for each size it prints the median fit time (of --repeats rounds, in which every fit
runs once in turn, after one untimed round) of plain-linear,
guided-linear, plain-cubic and guided-cubic (6 components) as a ratio to
``sklearn.decomposition.PCA(n_components=6, svd_solver="covariance_eigh").fit(X)``
timed in the same run, and the peak memory each fit allocates beyond X, as a
multiple of X's size (numpy's allocations, traced by tracemalloc). It also times one
read of X (``X @ v``), the least that a pass over the data can cost.

    python benchmarks/fit_scaling.py                 # every size of the study's table
    python benchmarks/fit_scaling.py --sizes 5743x81 50000x150 --repeats 3
    python benchmarks/fit_scaling.py --dtype float32
    python benchmarks/fit_scaling.py --solver compiled   # the compiled engine at every size

``--processes`` instead times each fit as a whole process, as a workflow job runs it: a fresh
Python starts, imports gnome, reads X from a .npy file, fits and exits.  For each size and
model it prints the median wall time (of --repeats) of the numpy engine, of the compiled
engine with its compiled code cached (NUMBA_CACHE_DIR filled by one untimed run), and of the
compiled engine with that cache empty (a new empty folder per run, so it compiles: one run
unless --cold-repeats says otherwise, at the sizes of --cold-sizes, by default all: compiling
takes about as long at every size), their ratios, and the time of a process that reads X and
imports gnome without fitting.  The processes inherit the environment, so set
OPENBLAS_CORETYPE=Nehalem for the workflow's kernels:

    OPENBLAS_CORETYPE=Nehalem python benchmarks/fit_scaling.py --processes --sizes 5661x81 50000x150

The dense-mesh size (20000 x 15000) is not compared with scikit-learn's
covariance solver by default (it forms a 15000 x 15000 matrix, which is what
the models avoid there); --dense-reference adds it.
"""

from __future__ import annotations

import argparse
import gc
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
import tracemalloc
from pathlib import Path

import numpy as np

from gnome import Model

SIZES = ["5743x81", "50000x150", "200000x300", "1000000x300", "20000x15000"]
DENSE_VARS = 5000
N_COMPONENTS = 6
# OpenBLAS's idle threads spin for about 0.1 s after a call (OPENBLAS_THREAD_TIMEOUT),
# numba's OpenMP threads for less: a fit that starts sooner shares the cores with them.
PAUSE = 0.2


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


def median_times(fits, X, repeats):
    """Median wall time of each ``fit(X)`` over ``repeats`` rounds.

    Each round runs every fit once, in turn, so that a machine that speeds up or
    slows down during the run changes all of them alike; repeated timings
    follow one untimed round, which loads code.  Each fit starts PAUSE seconds
    after the previous one, when no library's idle threads still spin from it.
    """
    times = {name: [] for name in fits}
    for round_ in range(repeats + (repeats > 1)):
        for name, fit in fits.items():
            gc.collect()
            time.sleep(PAUSE)
            start = time.perf_counter()
            fit(X)
            if round_ or repeats == 1:
                times[name].append(time.perf_counter() - start)
    return {name: statistics.median(values) for name, values in times.items()}


def peak_memory(fit, X):
    """Peak traced allocation of ``fit(X)`` (numpy's included) as a multiple of X.nbytes."""
    gc.collect()
    tracemalloc.start()
    fit(X)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    return peak / X.nbytes


MODELS = [("plain-linear", 1, False), ("guided-linear", 1, True), ("plain-cubic", 3, False), ("guided-cubic", 3, True)]

# What each timed process runs: arguments are the .npy file, the degree, "guided" or
# "plain", and the solver ("none": import gnome and read X, fit nothing).
CHILD = """
import sys
import numpy as np
from gnome import Model
path, degree, kind, solver = sys.argv[1:]
X = np.load(path)
if solver != "none":
    rng = np.random.default_rng(1)
    markers = rng.choice(X.shape[1] // 3, size=({n}, 3), replace=False)
    guides = [np.sort((m[:, None] * 3 + np.arange(3)).ravel()) for m in markers] if kind == "guided" else None
    model = Model({n}, degree=int(degree), guides=guides, solver=solver).fit(X)
    assert model.fit_solver_ == solver
""".format(n=N_COMPONENTS)


def process_seconds(path, degree, guided, solver, cache):
    """Wall time of one fresh Python process that reads X and fits (``cache``: NUMBA_CACHE_DIR)."""
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache))
    command = [sys.executable, "-c", CHILD, str(path), str(degree), "guided" if guided else "plain", solver]
    start = time.perf_counter()
    subprocess.run(command, env=env, check=True)
    return time.perf_counter() - start


def whole_processes(args):
    """The --processes table: both engines as whole processes, cache warm and cold, side by side."""
    print(f"# {platform.node()} {platform.machine()}, numpy {np.__version__}, {os.cpu_count()} cores, "
          f"OPENBLAS_CORETYPE={os.environ.get('OPENBLAS_CORETYPE', '(unset)')}, load {os.getloadavg()[0]:.2f}")
    print(f"# whole-process seconds: median of {args.repeats} (cold: of {args.cold_repeats}); {N_COMPONENTS} components")
    print(f"{'size':>13} {'model':>14} {'read only':>9} {'numpy':>7} {'warm':>7} {'cold':>7} {'numpy/warm':>10} {'numpy/cold':>10}")
    with tempfile.TemporaryDirectory(prefix="fit-scaling-") as folder:
        folder = Path(folder)
        warm = folder / "warm-cache"
        for size in args.sizes:
            n_frames, n_vars = (int(v) for v in size.lower().split("x"))
            path = folder / f"{size}.npy"
            np.save(path, make_data(n_frames, n_vars, np.dtype(args.dtype)))
            read_only = statistics.median(process_seconds(path, 1, False, "none", warm) for _ in range(args.repeats))
            for name, degree, guided in MODELS:
                process_seconds(path, degree, guided, "compiled", warm)  # fills the cache, untimed
                numpy_times, warm_times, cold_times = [], [], []
                cold_repeats = args.cold_repeats if args.cold_sizes is None or size in args.cold_sizes else 0
                # In turn, so a machine that slows down during the run slows all alike.
                for round_ in range(max(args.repeats, cold_repeats)):
                    if round_ < args.repeats:
                        numpy_times.append(process_seconds(path, degree, guided, "numpy", warm))
                        warm_times.append(process_seconds(path, degree, guided, "compiled", warm))
                    if round_ < cold_repeats:
                        cold = Path(tempfile.mkdtemp(prefix="cold-cache-", dir=folder))
                        cold_times.append(process_seconds(path, degree, guided, "compiled", cold))
                seconds = [statistics.median(t) if t else float("nan") for t in (numpy_times, warm_times, cold_times)]
                print(
                    f"{size:>13} {name:>14} {read_only:9.2f} {seconds[0]:7.2f} {seconds[1]:7.2f} {seconds[2]:7.2f} "
                    f"{seconds[0] / seconds[1]:10.2f} {seconds[0] / seconds[2]:10.2f}",
                    flush=True,
                )
            path.unlink()


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--sizes", nargs="+", default=SIZES, help="n_frames x n_vars, e.g. 5743x81")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--dtype", choices=["float64", "float32"], default="float64")
    parser.add_argument("--dense-reference", action="store_true", help="also time sklearn on dense meshes")
    parser.add_argument("--solver", choices=["auto", "numpy", "compiled"], default="auto", help="Model(solver=...) in process")
    parser.add_argument("--processes", action="store_true", help="time whole processes of both engines instead")
    parser.add_argument("--cold-repeats", type=int, default=1, help="--processes: runs with the cache empty")
    parser.add_argument("--cold-sizes", nargs="*", help="--processes: the sizes timed with the cache empty (default: all)")
    args = parser.parse_args()
    if args.processes:
        whole_processes(args)
        return

    from sklearn.decomposition import PCA
    from threadpoolctl import threadpool_info

    blas = ", ".join(f"{i['internal_api']} {i.get('version')} ({i.get('num_threads')} threads)" for i in threadpool_info())
    print(f"# {platform.node()} {platform.machine()}, numpy {np.__version__}, {blas}")
    print(f"# dtype {args.dtype}, median of {args.repeats}, {N_COMPONENTS} components, solver {args.solver!r}, "
          f"OPENBLAS_CORETYPE={os.environ.get('OPENBLAS_CORETYPE', '(unset)')}")
    print(f"{'size':>13} {'model':>14} {'seconds':>9} {'x sklearn':>10} {'memory x X':>11}")
    for size in args.sizes:
        n_frames, n_vars = (int(v) for v in size.lower().split("x"))
        X = make_data(n_frames, n_vars, np.dtype(args.dtype))
        dense = n_vars > DENSE_VARS
        repeats = 1 if dense else args.repeats
        guides = guides_for(n_vars)
        fits = {}
        if not dense or args.dense_reference:
            fits["sklearn PCA"] = lambda data: PCA(n_components=N_COMPONENTS, svd_solver="covariance_eigh").fit(data)
            # One read of X from memory (a matrix-vector product): a polynomial component costs
            # at least one, as does the range of the linear scores.
            vector = np.ones(n_vars, dtype=X.dtype)
            fits["one pass (X@v)"] = lambda data: data @ vector
        for name, degree, guided in MODELS:
            fits[name] = lambda data, degree=degree, guided=guided: Model(
                N_COMPONENTS, degree=degree, guides=guides if guided else None, solver=args.solver
            ).fit(data)
        seconds = median_times(fits, X, repeats)
        reference = seconds.get("sklearn PCA")
        for name, fit in fits.items():
            ratio = f"{seconds[name] / reference:10.2f}" if reference else f"{'-':>10}"
            memory = "-" if name == "one pass (X@v)" else f"{peak_memory(fit, X):.2f}"
            print(f"{size:>13} {name:>14} {seconds[name]:9.3f} {ratio} {memory:>11}", flush=True)
        del X
        gc.collect()


if __name__ == "__main__":
    main()
