"""Guided, polynomial articulatory models: the iterative procedure of gnoME.

Components are found one at a time on the residual data.  For component k:

1. the direction ``d_k`` is the first right singular vector of the residual
   restricted to the component's guide columns (all columns for a plain model);
2. its score ``s_k = R[:, guide] @ d_k`` (one value per frame) predicts all
   columns of the residual by least squares on the polynomial basis
   ``[1, z, z**2, ..., z**degree]`` of the standardized score
   ``z = (s_k - score_mean) / score_std``;
3. that prediction is subtracted and the next component is found on what
   remains.

Two engines run this procedure and give the same model to rounding: a plain
numpy one (:mod:`gnome._numpy_engine`), the procedure as written, for inputs of
up to NUMPY_MAX_VALUES values and guides of up to NUMPY_MAX_GUIDE_COLUMNS
columns, and a compiled one (:mod:`gnome._engine`, numba)
that never copies the data, above that (``solver``; the route a fit took is
``fit_solver_``).  numba is imported only when the compiled engine runs.

With ``degree=1`` and no guides the model is principal component analysis
(the regression of the residual on a principal score is the deflation
``R - s d^T``).  Reference: Badin et al.'s guided PCA for articulatory
models, and its non-linear extension "gnoME" (guided non-linear model
estimation, AVSP 2008).

Columns of ``X`` are ``marker * n_dims + axis`` when ``X`` is built from
coordinates of shape (n_frames, n_markers, n_dims) by ``reshape``.
"""

from __future__ import annotations

import numpy as np

from . import _numpy_engine, model_file
from ._contract import check_finite as _check_finite
from .files import write_text
from .model_file import FORMAT_NAME, FORMAT_VERSION, MAX_DEGREE, ModelFileError  # noqa: F401 (what load raises)


#: The values of ``Model(solver=...)``: the engine a fit runs on.
SOLVERS = ("auto", "numpy", "compiled")
#: ``solver="auto"`` takes the numpy engine for X of up to this many values
#: (n_frames * n_vars) and the compiled engine above it: below it the numpy engine's
#: whole-process time (Python started, data read, model fitted) stays under the
#: compiled engine's even with its compiled code cached (docs/engine.md).
NUMPY_MAX_VALUES = 5_000_000
#: ... and for guides of up to this many columns (all columns for a plain model): the
#: numpy engine decomposes each guide's covariance in full, per component.
NUMPY_MAX_GUIDE_COLUMNS = 512


class Model:
    """Sequential guided polynomial model of multivariate movement data.

    Parameters
    ----------
    n_components : int
        Number of components to find, one after another.
    degree : int
        Polynomial degree of the regression of all variables on each score
        (1 = linear, 3 = cubic), 1 to 5.
    guides : sequence of n_components sequences of int, or None
        Column indices of ``X`` from which each component's direction is
        computed; None for a plain model (every component from all columns).
    component_names : sequence of str, or None
        A name per component (``"jaw"``, ``"lips"``...); default ``"c1"``...
    solver : {"auto", "numpy", "compiled"}
        The engine that fits.  ``"numpy"`` runs the procedure as written on a
        float64 copy of X (numpy only; about two copies of X at its peak);
        ``"compiled"`` runs compiled loops (numba) that never copy X nor the
        residual, and compiles them on first use (about 20 s, then cached);
        ``"auto"`` takes ``"numpy"`` for X of up to ``NUMPY_MAX_VALUES`` values
        whose widest guide (all columns for a plain model) has at most
        ``NUMPY_MAX_GUIDE_COLUMNS`` columns, and ``"compiled"`` otherwise or
        whenever ``covariance=False``.  Both give
        the same model to rounding (tested to 1e-9 against the naive algorithm).
    covariance : {"auto", True, False}
        Whether the compiled engine may keep the n_vars x n_vars covariance of
        the residual.  True: plain directions are its top eigenvectors (fastest
        for up to a few thousand variables); False: it is never formed and plain
        directions come from a Lanczos solver on the residual operator (dense
        meshes); ``"auto"``: True up to 4096 variables.  The numpy engine always
        forms each guide's covariance, so it refuses False.

    Attributes
    ----------
    mean_ : ndarray, shape (n_vars,)
    directions_ : list of ndarray, the unit direction of each component in
        its guide columns
    guide_columns_ : list of ndarray of int
    score_mean_, score_std_, score_min_, score_max_ : ndarray, shape (n_components,)
        Statistics of the training scores; the polynomial basis uses
        ``(score - score_mean_) / score_std_``.
    coefficients_ : list of ndarray, shape (degree + 1, n_vars)
        Least-squares coefficients of the residual on ``[1, z, ..., z**degree]``.
    variance_explained_ : ndarray, shape (n_components,)
        ``1 - |R_k|^2 / |X0|^2`` after k = 1..n_components components.
    total_variance_ : float
        ``|X0|^2 / n_frames``, the summed variance of all columns.
    fit_solver_ : {"numpy", "compiled"} or None
        The engine the fit ran on (``solver`` resolved); None for a model read
        from a file, which does not record it.
    fit_routes_ : tuple of str, one per component, or None
        How each component's least squares was solved: ``"qr"`` (numpy engine:
        Householder QR of the score's monomials), ``"guided"`` (compiled, guided:
        Gram-Schmidt QR of the monomials, one pass for all components),
        ``"covariance"`` (compiled, linear: from the covariance alone), or, for
        the compiled engine's plain polynomial components, ``"gram"`` (the Gram
        matrix of a Hermite basis formed in the score's pass), ``"orthonormalised"``
        (that basis orthonormalised first, when the Gram matrix is ill-conditioned)
        or ``"second pass"`` (a second pass over X, when even that basis is);
        None for a model read from a file.
    """

    def __init__(
        self, n_components=6, *, degree=1, guides=None, component_names=None, solver="auto", covariance="auto"
    ):
        self.n_components = n_components
        self.degree = degree
        self.guides = guides
        self.component_names = component_names
        self.solver = solver
        self.covariance = covariance

    # ------------------------------------------------------------------ checks
    def _check_params(self, n_vars):
        if isinstance(self.n_components, bool) or not isinstance(self.n_components, (int, np.integer)):
            raise ValueError(f"n_components must be an integer, got {self.n_components!r}")
        if self.n_components < 1:
            raise ValueError(f"n_components must be at least 1, got {self.n_components}")
        if (
            isinstance(self.degree, bool)
            or not isinstance(self.degree, (int, np.integer))
            or not 1 <= self.degree <= MAX_DEGREE
        ):
            raise ValueError(f"degree must be an integer from 1 to {MAX_DEGREE}, got {self.degree!r}")
        if self.guides is None:
            guides = [np.arange(n_vars)] * self.n_components
        else:
            if len(self.guides) != self.n_components:
                raise ValueError(
                    f"guides must give one column list per component: {self.n_components} "
                    f"components but {len(self.guides)} guides"
                )
            guides = []
            for k, guide in enumerate(self.guides):
                label = self._label(k)
                columns = np.asarray(guide)
                if columns.size == 0:
                    raise ValueError(f"component {label}: guide columns are empty")
                if columns.ndim != 1 or not np.issubdtype(columns.dtype, np.integer):
                    raise ValueError(f"component {label}: guide columns must be a flat list of integers, got {guide!r}")
                bad = columns[(columns < 0) | (columns >= n_vars)]
                if bad.size:
                    raise ValueError(
                        f"component {label}: guide columns {bad.tolist()} are out of range "
                        f"for data with {n_vars} columns"
                    )
                if np.unique(columns).size != columns.size:
                    raise ValueError(f"component {label}: guide columns repeat: {columns.tolist()}")
                guides.append(columns.astype(np.intp))
        if self.component_names is not None:
            if len(self.component_names) != self.n_components:
                raise ValueError(
                    f"component_names must name each of the {self.n_components} components, "
                    f"got {len(self.component_names)} names"
                )
            names = [str(name) for name in self.component_names]
        else:
            names = [f"c{k + 1}" for k in range(self.n_components)]
        return guides, names

    def _check_solver(self):
        if not isinstance(self.solver, str) or self.solver not in SOLVERS:
            raise ValueError(f"solver must be one of {', '.join(map(repr, SOLVERS))}, got {self.solver!r}")
        if not (isinstance(self.covariance, bool) or self.covariance == "auto"):
            raise ValueError(f"covariance must be 'auto', True or False, got {self.covariance!r}")
        if self.solver == "numpy" and self.covariance is False:
            raise ValueError(
                "covariance=False needs solver='compiled' (or 'auto'): the numpy engine forms each "
                "guide's covariance, all columns' for a plain model"
            )

    def _fit_solver(self, n_frames, n_vars, guides):
        """The engine a fit of X of this shape runs on (as scikit-learn's PCA resolves its svd_solver)."""
        if self.solver != "auto":
            return self.solver
        widest = max(columns.size for columns in guides)
        if self.covariance is False or n_frames * n_vars > NUMPY_MAX_VALUES or widest > NUMPY_MAX_GUIDE_COLUMNS:
            return "compiled"
        return "numpy"

    def _label(self, k):
        if self.component_names is not None and k < len(self.component_names):
            return f"{k + 1} ({self.component_names[k]!r})"
        return str(k + 1)

    @staticmethod
    def _check_data(X, name="X", *, finite=True):
        """``X`` as a 2-D float array, without copying float32 or float64 input."""
        X = np.asarray(X)
        if X.ndim != 2:
            raise ValueError(f"{name} must be 2-D (n_frames, n_vars), got shape {X.shape}")
        if not np.issubdtype(X.dtype, np.number) or np.issubdtype(X.dtype, np.complexfloating):
            raise ValueError(f"{name} must be real numbers, got dtype {X.dtype}")
        if X.dtype not in (np.float32, np.float64):
            X = X.astype(np.float64)
        if finite:
            _check_finite(X, name)
        return X

    def _check_fitted(self):
        if not hasattr(self, "mean_"):
            raise ValueError("this Model is not fitted yet: call fit(X) or Model.load(path) first")

    # ------------------------------------------------------------------ basis
    def _basis(self, scores, k):
        """Polynomial basis, shape (n_frames, degree + 1), of component k's scores.

        Inside the training range of the score this is ``[1, z, ..., z**degree]``
        with ``z = (score - score_mean) / score_std``.  Beyond it the powers of 2
        and more are held at their value at the nearer end of the range while
        ``z`` itself goes on, so the component continues linearly instead of
        letting a cubic run away on frames unlike any it was fitted to (its
        tangent there is often steep).  A linear model is unchanged, and so is
        every training frame.
        """
        scores = np.asarray(scores, dtype=np.float64)
        z = (scores - self.score_mean_[k]) / self.score_std_[k]
        low = (self.score_min_[k] - self.score_mean_[k]) / self.score_std_[k]
        high = (self.score_max_[k] - self.score_mean_[k]) / self.score_std_[k]
        basis = np.vander(np.clip(z, low, high), self.degree_ + 1, increasing=True)
        basis[:, 1] = z
        return basis

    # ------------------------------------------------------------------ fit
    def fit(self, X, y=None):
        """Find the components of ``X``, shape (n_frames, n_vars); returns self.

        ``X`` may be float32 or float64 and is never copied whole: the data are
        read in row blocks converted to float64 (one working buffer), see
        :mod:`gnome._engine` for the algorithm.  The numpy engine (small X, see
        ``solver``) works on one float64 copy of X instead.
        """
        self._check_solver()
        self._fit(self._check_data(X, finite=False))
        return self

    def _fit(self, X, *, shared=None, residual_after=None, residual_out=None):
        """:meth:`fit` on checked ``X``; returns the residual after ``residual_after`` components, or None.

        ``shared`` is a dict kept by several fits on the same X (:func:`fit_models`):
        the numpy engine's :func:`~gnome._numpy_engine.centre` of X is made once, there
        (of X itself, overwritten, when ``shared["overwrite"]``).  ``residual_out``
        receives the residual when given.
        """
        n_frames, n_vars = X.shape
        guides, names = self._check_params(n_vars)
        if n_frames < self.degree + 2:
            raise ValueError(
                f"X has {n_frames} frames, but a degree-{self.degree} regression needs at least "
                f"{self.degree + 2} (degree + 1 coefficients and a residual)"
            )
        limit = min(n_frames - 1, n_vars)
        if self.guides is None and self.n_components > limit:
            raise ValueError(
                f"n_components={self.n_components} is larger than possible for X of shape "
                f"{X.shape} (at most {limit})"
            )
        solver = self._fit_solver(n_frames, n_vars, guides)
        arguments = dict(
            guides=None if self.guides is None else guides,
            n_components=self.n_components,
            degree=int(self.degree),
            label=self._label,
        )
        if solver == "numpy":
            centred = None
            if shared is not None:
                if "centred" not in shared:
                    shared["centred"] = _numpy_engine.centre(X, overwrite=shared.get("overwrite", False))
                centred = shared["centred"]
            fitted = _numpy_engine.fit_components(
                X, centred=centred, residual_after=residual_after, residual_out=residual_out, **arguments
            )
        else:
            # Imported here, not with this module: it loads scipy's sparse solvers, and numba
            # when its loops first run, which a numpy fit never needs.
            from . import _engine

            fitted = _engine.fit_components(X, covariance=self.covariance, **arguments)
        self.fit_solver_ = solver
        self.fit_routes_ = fitted.routes
        self.degree_ = int(self.degree)
        self.guide_columns_ = guides
        self.component_names_ = names
        self.mean_ = fitted.mean
        self.directions_ = fitted.directions
        self.coefficients_ = fitted.coefficients
        self.score_mean_ = fitted.score_mean
        self.score_std_ = fitted.score_std
        self.score_min_ = fitted.score_min
        self.score_max_ = fitted.score_max
        self.n_frames_ = n_frames
        self.n_vars_ = n_vars
        self.total_variance_ = fitted.total / n_frames
        self.variance_explained_ = 1.0 - fitted.remaining / fitted.total
        if residual_after is None or fitted.residual is not None:
            return fitted.residual
        residual = X - self.inverse_transform(self.transform(X)[:, :residual_after])
        if residual_out is None:
            return residual
        residual_out[...] = residual
        return residual_out

    # ------------------------------------------------------------------ use
    def transform(self, X):
        """Scores, shape (n_frames, n_components), of any frames ``X``.

        Computed component by component exactly as in fitting, so the score of
        component k depends only on components 1..k: one pass over ``X`` gives
        every ``X0[:, G_k] @ d_k``, and each earlier component's polynomial
        prediction is then subtracted from the later scores.
        """
        self._check_fitted()
        X = self._check_data(X)
        if X.shape[1] != self.mean_.size:
            raise ValueError(f"X has {X.shape[1]} columns, the model was fitted on {self.mean_.size}")
        n_components = len(self.directions_)
        embedded = np.zeros((self.mean_.size, n_components))
        for k, (columns, direction) in enumerate(zip(self.guide_columns_, self.directions_)):
            embedded[columns, k] = direction
        if X.dtype == np.float64:
            scores = X @ embedded
        else:
            # Row blocks, so float32 input is never upcast whole.
            scores = np.empty((X.shape[0], n_components))
            rows = max(1, (1 << 18) // max(X.shape[1], 1))
            for start in range(0, X.shape[0], rows):
                scores[start : start + rows] = X[start : start + rows].astype(np.float64) @ embedded
        scores -= self.mean_ @ embedded
        for k in range(n_components):
            basis = self._basis(scores[:, k], k)
            for later in range(k + 1, n_components):
                columns = self.guide_columns_[later]
                scores[:, later] -= basis @ (self.coefficients_[k][:, columns] @ self.directions_[later])
        return scores

    def inverse_transform(self, scores):
        """Reconstruct frames from scores, shape (n_frames, k) with k <= n_components.

        Only the first k components are used, so ``inverse_transform(scores[:, :k])``
        is the model truncated to k components.
        """
        self._check_fitted()
        scores = self._check_data(np.atleast_2d(scores), name="scores")
        n_used = scores.shape[1]
        if n_used > len(self.directions_):
            raise ValueError(f"scores has {n_used} columns, the model has {len(self.directions_)} components")
        reconstruction = np.tile(self.mean_, (scores.shape[0], 1))
        for k in range(n_used):
            reconstruction += self._basis(scores[:, k], k) @ self.coefficients_[k]
        return reconstruction

    # ------------------------------------------------------------------ file
    def to_dict(self, *, markers=None, n_dims=3, guide_axes=None):
        """The model as a JSON-ready dict (format ``gnome-model`` version 1).

        ``markers`` names the markers in column order (``n_vars / n_dims`` names);
        each component then lists the markers its guide columns belong to.
        """
        self._check_fitted()
        if markers is not None:
            markers = [str(m) for m in markers]
            if len(markers) * n_dims != self.n_vars_:
                raise ValueError(
                    f"{len(markers)} markers x {n_dims} dimensions do not match the model's {self.n_vars_} columns"
                )
        components = []
        for k in range(len(self.directions_)):
            columns = self.guide_columns_[k]
            plain = self.guides is None
            guide_markers = None
            if not plain and markers is not None:
                guide_markers = list(dict.fromkeys(markers[c // n_dims] for c in columns.tolist()))
            components.append(
                {
                    "name": self.component_names_[k],
                    "guide_markers": guide_markers,
                    "guide_axes": None if plain or guide_axes is None else guide_axes[k],
                    "guide_columns": None if plain else columns.tolist(),
                    "degree": self.degree_,
                    "direction": self.directions_[k].tolist(),
                    "score_mean": self.score_mean_[k],
                    "score_std": self.score_std_[k],
                    "score_min": self.score_min_[k],
                    "score_max": self.score_max_[k],
                    "coefficients": self.coefficients_[k].tolist(),
                    "variance_explained": self.variance_explained_[k],
                }
            )
        return {
            "format": FORMAT_NAME,
            "version": FORMAT_VERSION,
            "n_frames": self.n_frames_,
            "n_dims": n_dims,
            "markers": markers,
            "mean": self.mean_.tolist(),
            "total_variance": self.total_variance_,
            "components": components,
        }

    def save(self, path, *, markers=None, n_dims=3, guide_axes=None, extra=None):
        """Write the model to ``path`` as a model file (``docs/model-file.md``), atomically.

        ``extra`` adds the format's optional top-level keys (``model``, ``guide_set``,
        ``alignment``, ``max_gap_frames``).  The text is checked as :meth:`load` checks it
        before anything is written, so a file that would not load is never written
        (:class:`~gnome.model_file.ModelFileError`, naming the field).
        """
        document = self.to_dict(markers=markers, n_dims=n_dims, guide_axes=guide_axes)
        if extra:
            clash = set(extra) & set(document)
            if clash:
                raise ValueError(f"extra keys {sorted(clash)} would overwrite the model's own keys")
            document.update(extra)
        text = model_file.dumps(document)
        source = str(path)
        model_file.check(model_file.parse(text.encode("utf-8"), source=source), source=source, columns_of=guide_columns)
        write_text(text, path)

    @classmethod
    def from_dict(cls, document, *, source="model"):
        """Rebuild a fitted model from a model file's JSON (:meth:`to_dict` output).

        The whole document is checked first (:func:`gnome.model_file.check`); any problem
        raises :class:`~gnome.model_file.ModelFileError` naming ``source`` and the field.
        """
        content = model_file.check(document, source=source, columns_of=guide_columns)
        components = content["components"]
        mean = content["mean"]
        guided = components[0]["guide_columns"] is not None
        model = cls(
            len(components),
            degree=components[0]["degree"],
            guides=[c["guide_columns"] for c in components] if guided else None,
            component_names=[c["name"] for c in components],
        )
        model.guide_columns_, model.component_names_ = model._check_params(mean.size)
        model.degree_ = model.degree
        model.fit_solver_ = model.fit_routes_ = None
        model.mean_ = mean
        model.directions_ = [c["direction"] for c in components]
        model.coefficients_ = [c["coefficients"] for c in components]
        for key in ("score_mean", "score_std", "score_min", "score_max", "variance_explained"):
            setattr(model, key + "_", np.array([c[key] for c in components]))
        model.total_variance_ = content["total_variance"]
        model.n_frames_ = content["n_frames"]
        model.n_vars_ = mean.size
        # Metadata of the file, for tools that work in marker coordinates.
        model.markers_ = content["markers"]
        model.n_dims_ = content["n_dims"]
        model.alignment_ = content["alignment"]
        model.max_gap_frames_ = content["max_gap_frames"]
        return model

    @classmethod
    def load(cls, path, *, max_bytes=model_file.MAX_FILE_BYTES):
        """Read a model file written by :meth:`save`, checking all of it.

        A file larger than ``max_bytes`` is refused before it is read.  Every problem (a
        missing or unreadable file, text that is not UTF-8 JSON, any field of the wrong type,
        value or shape) raises :class:`~gnome.model_file.ModelFileError`, a ``ValueError``
        naming the file and the field.
        """
        document = model_file.read(path, max_bytes=max_bytes)
        return cls.from_dict(document, source=str(path))


def fit_models(models, X, *, residual_components=None, out=None, overwrite_x=False):
    """Fit each of ``models`` (unfitted :class:`Model` instances) on the same ``X``, shape (n_frames, n_vars).

    Each model ends as ``model.fit(X)`` leaves it, to the byte; the numpy engine
    centres X once for all of them (and forms the cross products of all columns
    once for the plain ones), with BLAS on one thread for the whole batch.

    residual_components : None, or k: also return, per model, the in-sample
        residual ``X - inverse_transform(transform(X)[:, :k])``, shape (n_frames,
        n_vars), which the numpy engine has at hand from the fit (to rounding).
    out : None, or one float64 C-ordered array of that shape per model, to write
        the residuals into (buffers reused from one call to the next).
    overwrite_x : the numpy engine may centre X in place (float64, C-ordered X is
        then overwritten) instead of copying it, when every model takes that engine.

    Returns the list of residuals (None without ``residual_components``).  A model
    that cannot be fitted raises its :meth:`Model.fit` error; the models before it
    stay fitted.
    """
    models = list(models)
    for model in models:
        model._check_solver()
    X = Model._check_data(X, finite=False)
    if residual_components is not None and (
        isinstance(residual_components, bool)
        or not isinstance(residual_components, (int, np.integer))
        or not 1 <= residual_components <= min(model.n_components for model in models)
    ):
        raise ValueError(
            f"residual_components must be an integer from 1 to the models' fewest components, "
            f"got {residual_components!r}"
        )
    if out is not None:
        out = list(out)
        if residual_components is None or len(out) != len(models):
            raise ValueError(f"out must give one array per model ({len(models)}) with residual_components")
        for array in out:
            if array.shape != X.shape or array.dtype != np.float64 or not array.flags.c_contiguous:
                raise ValueError(
                    f"out: each array must be float64, C-ordered, of shape {X.shape}, got {array.dtype} {array.shape}"
                )
    else:
        out = [None] * len(models)
    shared = {}
    if overwrite_x:
        n_frames, n_vars = X.shape
        solvers = {model._fit_solver(n_frames, n_vars, model._check_params(n_vars)[0]) for model in models}
        shared["overwrite"] = solvers == {"numpy"}
    residuals = []
    with _numpy_engine.one_blas_thread():
        for model, residual_out in zip(models, out):
            residuals.append(
                model._fit(X, shared=shared, residual_after=residual_components, residual_out=residual_out)
            )
    return residuals if residual_components is not None else None


#: Guide axis letters by number of dimensions, in column order: the anatomical directions
#: x lateral, y anterior, z vertical; 2-D (midsagittal) data are anterior, vertical (see gnome.axes).
GUIDE_AXIS_LETTERS = {3: "xyz", 2: "yz"}


def guide_axis_letters(n_dims):
    """The axis letters of data with ``n_dims`` coordinates per marker: ``"xyz"``, or ``"yz"`` for 2-D."""
    if n_dims not in GUIDE_AXIS_LETTERS:
        raise ValueError(f"n_dims must be 2 (midsagittal data) or 3, got {n_dims!r}")
    return GUIDE_AXIS_LETTERS[n_dims]


def guide_columns(markers, guide_markers, axes=None, *, n_dims=3, context="guide"):
    """Column indices of ``guide_markers`` (and optionally only ``axes``, e.g. ``"yz"``).

    Axis letters name anatomical directions, whatever the recording system: ``x`` lateral
    (+ towards the speaker's left), ``y`` anterior, ``z`` vertical, so for 3-D data they are
    columns 0, 1, 2 of each marker and for 2-D (midsagittal) data ``y`` and ``z`` are
    columns 0 and 1; ``x`` is refused there.
    """
    markers = list(markers)
    if not guide_markers:
        raise ValueError(f"{context}: names no markers")
    axis_letters = guide_axis_letters(n_dims)
    if axes is None:
        axis_index = list(range(n_dims))
    else:
        axis_index = []
        for letter in axes:
            if n_dims == 2 and letter == "x":
                raise ValueError(
                    f"{context}: axis 'x' (lateral) is not in 2-D data: midsagittal data have no lateral "
                    "axis, only y (anterior) and z (vertical)"
                )
            if letter not in axis_letters:
                raise ValueError(f"{context}: axis {letter!r} is not one of {list(axis_letters)}")
            axis_index.append(axis_letters.index(letter))
        if not axis_index or len(set(axis_index)) != len(axis_index):
            raise ValueError(f"{context}: axes {axes!r} must name each of {list(axis_letters)} at most once")
    columns = []
    for marker in guide_markers:
        if marker not in markers:
            raise ValueError(f"{context}: marker {marker!r} is not in the data (markers are: {', '.join(markers)})")
        position = markers.index(marker)
        columns.extend(position * n_dims + axis for axis in axis_index)
    return np.asarray(columns, dtype=np.intp)

