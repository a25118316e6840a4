# Reference client for gnoME model files (format "gnome-model", version 1) in R.
#
# source("clients/R/gnome.R") defines gnome_load(), gnome_encode() and gnome_decode(),
# which encode frames to component scores and decode scores to frames exactly as
# Python's gnome.Model.transform and gnome.Model.inverse_transform do.  Needs the
# jsonlite package (Debian: r-cran-jsonlite; elsewhere install.packages("jsonlite")).

#' Read a gnoME model file
#'
#' Reads and checks a model file as the workflow writes it to
#' `results/models/{model}.json` (or `gnome fit` writes it).
#'
#' @param path Name of the JSON model file.
#' @return A list of class `gnome_model` with
#'   `format`, `version` ("gnome-model", 1);
#'   `n_dims` (3: x lateral, y anterior, z vertical; or 2, midsagittal: anterior, vertical);
#'   `markers` (marker names in column order, or NULL); `n_vars` (n_markers * n_dims);
#'   `n_frames`, `total_variance`; `mean` (numeric, length n_vars);
#'   `alignment`, `max_gap_frames` (as in the file, NULL when absent: these functions
#'   neither align heads nor fill gaps, so frames must already be in the model's head frame);
#'   `components`, a list in the order found, each a list with
#'   `name`, `degree` (1 to 5), `guide_markers`, `guide_axes`,
#'   `guide_columns` (1-BASED column indices; the file holds them 0-based; `1:n_vars`
#'   for a plain model), `direction` (unit vector over `guide_columns`),
#'   `score_mean`, `score_std`, `score_min`, `score_max` (training score statistics),
#'   `coefficients` (matrix (degree + 1) x n_vars: the regression of the residual on
#'   `[1, z, ..., z^degree]`, `z = (score - score_mean) / score_std`) and
#'   `variance_explained` (cumulative, after this component).
#' @details Data column `(m - 1) * n_dims + a` holds axis `a` of marker `m` (1-based; the
#'   file numbers columns `marker_index * n_dims + axis` from 0).
#' @examples
#' model <- gnome_load("results/models/gnome.json")
#' scores <- gnome_encode(model, X)
#' X_hat <- gnome_decode(model, scores)
gnome_load <- function(path) {
  if (!is.character(path) || length(path) != 1) {
    stop("gnome_load: path must be one file name", call. = FALSE)
  }
  if (!file.exists(path) || dir.exists(path)) {
    stop(sprintf("%s: no such model file", path), call. = FALSE)
  }
  doc <- tryCatch(
    jsonlite::read_json(path, simplifyVector = FALSE),
    error = function(e) stop(sprintf("%s: not valid JSON (%s)", path, conditionMessage(e)), call. = FALSE)
  )
  if (!is.list(doc) || !identical(doc$format, "gnome-model")) {
    stop(sprintf("%s: not a gnome-model file (key 'format' is missing or different)", path), call. = FALSE)
  }
  if (!identical(as.numeric(doc$version), 1)) {
    found <- if (is.null(doc$version)) "missing" else as.character(jsonlite::toJSON(doc$version, auto_unbox = TRUE))
    stop(sprintf("%s: format version %s is not supported (these clients read version 1)", path, found), call. = FALSE)
  }
  for (key in c("mean", "components", "n_frames", "total_variance")) {
    if (is.null(doc[[key]])) {
      stop(sprintf("%s: malformed model file (key '%s' is missing)", path, key), call. = FALSE)
    }
  }
  numbers <- function(values) as.numeric(unlist(values))
  mean <- numbers(doc$mean)
  n_vars <- length(mean)
  n_dims <- if (is.null(doc$n_dims)) 3 else as.numeric(doc$n_dims)
  markers <- if (is.null(doc$markers)) NULL else as.character(unlist(doc$markers))
  if (!is.null(markers) && length(markers) * n_dims != n_vars) {
    stop(sprintf("%s: %d markers x %d dimensions do not match the %d values of 'mean'",
                 path, length(markers), n_dims, n_vars), call. = FALSE)
  }
  if (length(doc$components) == 0) {
    stop(sprintf("%s: the model has no components", path), call. = FALSE)
  }
  fields <- c("name", "degree", "guide_markers", "guide_axes", "guide_columns", "direction",
              "score_mean", "score_std", "score_min", "score_max", "coefficients", "variance_explained")
  components <- lapply(seq_along(doc$components), function(k) {
    raw <- doc$components[[k]]
    missing <- setdiff(fields, names(raw))
    if (length(missing) > 0) {
      stop(sprintf("%s: malformed model file (component %d has no key '%s')", path, k, missing[1]), call. = FALSE)
    }
    label <- sprintf("component %d ('%s')", k, raw$name)
    degree <- as.numeric(raw$degree)
    if (length(degree) != 1 || degree != round(degree) || degree < 1 || degree > 5) {
      stop(sprintf("%s: %s: degree must be an integer from 1 to 5, got %s",
                   path, label, jsonlite::toJSON(raw$degree, auto_unbox = TRUE)), call. = FALSE)
    }
    if (is.null(raw$guide_columns)) {
      columns <- seq_len(n_vars) # a plain model: every column
    } else {
      columns <- numbers(raw$guide_columns)
      bad <- columns[columns != round(columns) | columns < 0 | columns >= n_vars]
      if (length(bad) > 0) {
        stop(sprintf("%s: %s: guide_columns must be integers from 0 to %d (0-based), got %s",
                     path, label, n_vars - 1, paste(bad, collapse = ", ")), call. = FALSE)
      }
      columns <- as.integer(columns) + 1L # 0-based in the file, 1-based here
    }
    direction <- numbers(raw$direction)
    if (length(direction) != length(columns)) {
      stop(sprintf("%s: %s: direction has %d values for %d guide columns",
                   path, label, length(direction), length(columns)), call. = FALSE)
    }
    rows <- raw$coefficients
    if (length(rows) != degree + 1 || any(lengths(rows) != n_vars)) {
      stop(sprintf(paste0("%s: %s: coefficients have shape %d x %s, expected %d x %d ",
                          "(degree + 1 rows, one column per data column)"),
                   path, label, length(rows), paste(unique(lengths(rows)), collapse = "/"),
                   degree + 1, n_vars), call. = FALSE)
    }
    list(
      name = as.character(raw$name),
      degree = degree,
      guide_markers = if (is.null(raw$guide_markers)) NULL else as.character(unlist(raw$guide_markers)),
      guide_axes = raw$guide_axes,
      guide_columns = columns,
      direction = direction,
      score_mean = as.numeric(raw$score_mean),
      score_std = as.numeric(raw$score_std),
      score_min = as.numeric(raw$score_min),
      score_max = as.numeric(raw$score_max),
      coefficients = matrix(numbers(rows), nrow = degree + 1, byrow = TRUE),
      variance_explained = as.numeric(raw$variance_explained)
    )
  })
  structure(
    list(
      format = doc$format, version = 1, n_dims = n_dims, markers = markers, n_vars = n_vars,
      n_frames = as.numeric(doc$n_frames), total_variance = as.numeric(doc$total_variance),
      mean = mean, alignment = doc$alignment, max_gap_frames = doc$max_gap_frames,
      components = components
    ),
    class = "gnome_model"
  )
}

#' Polynomial basis of one component's scores
#'
#' `[1, z, z^2, ..., z^degree]` with the standardised score
#' `z = (score - score_mean) / score_std`.  Beyond the training range
#' `[score_min, score_max]` the powers from 2 up are taken at the nearer end of the
#' range while `z` itself goes on, so beyond its range a component continues
#' linearly (a linear model is unchanged, and so is every score inside the range).
#'
#' @param component One element of a model's `components` (see [gnome_load()]).
#' @param score Numeric vector, one score per frame.
#' @return Matrix n_frames x (degree + 1).
#' @keywords internal
gnome_basis <- function(component, score) {
  z <- (as.numeric(score) - component$score_mean) / component$score_std
  low <- (component$score_min - component$score_mean) / component$score_std
  high <- (component$score_max - component$score_mean) / component$score_std
  held <- z
  held[!is.na(z) & z < low] <- low
  held[!is.na(z) & z > high] <- high
  basis <- matrix(1, nrow = length(z), ncol = component$degree + 1)
  # Powers as running products, the order in which numpy.vander forms them.
  for (power in seq_len(component$degree)) {
    basis[, power + 1] <- basis[, power] * held
  }
  basis[, 2] <- z
  basis
}

#' Encode frames to component scores
#'
#' Scores frames as Python's `gnome.Model.transform` does: with the residual
#' `R = X - mean`, component k's score is `R[, guide_columns] %*% direction`, then
#' `R <- R - gnome_basis(component, score) %*% coefficients`, so the score of
#' component k depends only on components 1 to k.
#'
#' @param model A model from [gnome_load()], or the name of a model file.
#' @param X Numeric matrix n_frames x n_vars in mm, in the model's head frame; column
#'   `(m - 1) * n_dims + a` holds axis `a` of marker `m` (markers in the order of
#'   `model$markers`).  An array `coords` n_frames x n_markers x n_dims becomes
#'   `X <- matrix(aperm(coords, c(1, 3, 2)), nrow = dim(coords)[1])`.
#' @return Matrix n_frames x n_components, columns named after the components.  A
#'   frame with a missing (NA/NaN) or infinite value gets NaN scores, as frames lacking
#'   a marker get empty parameters from `gnome encode`.
#' @examples
#' model <- gnome_load("gnome.json")
#' scores <- gnome_encode(model, X)
#' jaw <- scores[, 1]
gnome_encode <- function(model, X) {
  if (is.character(model)) model <- gnome_load(model)
  if (is.data.frame(X)) X <- as.matrix(X)
  if (is.null(dim(X)) && is.numeric(X)) X <- matrix(X, nrow = 1) # one frame
  if (!is.numeric(X) || length(dim(X)) != 2) {
    stop(sprintf("gnome_encode: X must be a numeric matrix n_frames x n_vars, got %s of dimensions %s",
                 class(X)[1], paste(dim(X), collapse = " x ")), call. = FALSE)
  }
  if (ncol(X) != model$n_vars) {
    stop(sprintf("gnome_encode: X has %d columns, the model has %d (%d markers x %d dimensions)",
                 ncol(X), model$n_vars, model$n_vars %/% model$n_dims, model$n_dims), call. = FALSE)
  }
  storage.mode(X) <- "double"
  components <- model$components
  n_components <- length(components)
  # Each direction placed in its guide columns: one product scores every component's raw projection.
  embedded <- matrix(0, nrow = model$n_vars, ncol = n_components)
  for (k in seq_len(n_components)) {
    embedded[components[[k]]$guide_columns, k] <- components[[k]]$direction
  }
  scores <- X %*% embedded
  scores <- sweep(scores, 2, drop(model$mean %*% embedded))
  for (k in seq_len(n_components - 1)) {
    later <- (k + 1):n_components
    basis <- gnome_basis(components[[k]], scores[, k])
    # What component k predicts, projected on each later direction, leaves the later scores.
    scores[, later] <- scores[, later, drop = FALSE] -
      basis %*% (components[[k]]$coefficients %*% embedded[, later, drop = FALSE])
  }
  scores[rowSums(!is.finite(X)) > 0, ] <- NaN
  colnames(scores) <- vapply(components, function(component) component$name, "")
  scores
}

#' Decode component scores to frames
#'
#' Reconstructs frames as Python's `gnome.Model.inverse_transform` does:
#' `X = mean + sum over k of gnome_basis(component_k, scores[, k]) %*% coefficients_k`.
#' Only the first k components are used, so `gnome_decode(model, scores[, 1:k, drop = FALSE])`
#' is the model truncated to k components.
#'
#' @param model A model from [gnome_load()], or the name of a model file.
#' @param scores Numeric matrix n_frames x k, k at most the number of components (a
#'   vector is one frame).
#' @return Matrix n_frames x n_vars in mm, in the model's head frame; column
#'   `(m - 1) * n_dims + a` holds axis `a` of marker `m`; as an array n_frames x
#'   n_markers x n_dims:
#'   `aperm(array(X, c(nrow(X), model$n_dims, model$n_vars / model$n_dims)), c(1, 3, 2))`.
#'   A row of scores with a missing or infinite value gives a NaN frame.
#' @examples
#' model <- gnome_load("gnome.json")
#' jaw <- model$components[[1]]
#' # the jaw component alone, from -2 to +2 training standard deviations (one column)
#' X <- gnome_decode(model, cbind(jaw$score_mean + jaw$score_std * seq(-2, 2, by = 0.5)))
gnome_decode <- function(model, scores) {
  if (is.character(model)) model <- gnome_load(model)
  if (is.data.frame(scores)) scores <- as.matrix(scores)
  if (is.null(dim(scores)) && is.numeric(scores)) scores <- matrix(scores, nrow = 1) # one frame
  if (!is.numeric(scores) || length(dim(scores)) != 2) {
    stop(sprintf("gnome_decode: scores must be a numeric matrix n_frames x k, got %s of dimensions %s",
                 class(scores)[1], paste(dim(scores), collapse = " x ")), call. = FALSE)
  }
  if (ncol(scores) > length(model$components)) {
    stop(sprintf("gnome_decode: scores has %d columns, the model has %d components",
                 ncol(scores), length(model$components)), call. = FALSE)
  }
  storage.mode(scores) <- "double"
  X <- matrix(model$mean, nrow = nrow(scores), ncol = model$n_vars, byrow = TRUE)
  for (k in seq_len(ncol(scores))) {
    X <- X + gnome_basis(model$components[[k]], scores[, k]) %*% model$components[[k]]$coefficients
  }
  X[rowSums(!is.finite(scores)) > 0, ] <- NaN
  X
}
