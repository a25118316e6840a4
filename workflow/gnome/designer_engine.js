// The procedure of gnome.Model for the guide designer (gnome/designer.py), one component at a
// time on the residual, every array float64. designEngine(X, ...) takes the frames, row-major
// (n_frames x n_markers * n_dims, mm), and returns what the page's controls call.
function designEngine(X, nFrames, nMarkers, nDims) {
  const nVars = nMarkers * nDims;
  // As gnome._engine: a residual below this share of the total has no variance left, and a
  // basis column whose Gram-Schmidt diagonal is below this share of the largest is dependent.
  const DEGENERATE_SHARE = 1e-24;
  const RANK_TOLERANCE = 1e-10;
  const ALL_COLUMNS = Array.from({ length: nVars }, function (_, v) { return v; });

  // The mean as gnome._engine takes it: sums about the first frame, then shifted back.
  const mean = new Float64Array(nVars);
  for (let i = 0; i < nFrames; i++) {
    const row = i * nVars;
    for (let v = 0; v < nVars; v++) mean[v] += X[row + v] - X[v];
  }
  for (let v = 0; v < nVars; v++) mean[v] = X[v] + mean[v] / nFrames;
  const X0 = new Float64Array(nFrames * nVars);
  let total = 0;
  for (let i = 0; i < X0.length; i++) {
    const value = X[i] - mean[i % nVars];
    X0[i] = value;
    total += value * value;
  }
  const floor = DEGENERATE_SHARE * total;
  const C0 = crossProducts(X0);

  // ---------------------------------------------------------------- small algebra
  // R^T R of a row-major n x p residual, p x p, both triangles.
  function crossProducts(R) {
    const C = new Float64Array(nVars * nVars);
    for (let i = 0; i < nFrames; i++) {
      const row = i * nVars;
      for (let a = 0; a < nVars; a++) {
        const value = R[row + a];
        if (value === 0) continue;
        const out = a * nVars;
        for (let b = a; b < nVars; b++) C[out + b] += value * R[row + b];
      }
    }
    mirror(C, nVars);
    return C;
  }

  function mirror(C, size) {
    for (let a = 0; a < size; a++) for (let b = a + 1; b < size; b++) C[b * size + a] = C[a * size + b];
  }

  // Eigenvalues (ascending) and unit eigenvectors (`columns`) of a symmetric matrix, by
  // Householder tridiagonalisation and the implicit QL algorithm (tred2 and tql2 of EISPACK, as
  // JAMA gives them): backward stable, so each vector is as accurate as LAPACK's.
  function symmetricEigen(A, n) {
    const V = [];
    for (let i = 0; i < n; i++) V.push(Float64Array.from(A.subarray(i * n, (i + 1) * n)));
    const d = new Float64Array(n), e = new Float64Array(n);
    tridiagonalize(V, d, e, n);
    // The QL rotations combine pairs of columns: held as contiguous arrays, they run faster.
    const columns = [];
    for (let j = 0; j < n; j++) {
      const column = new Float64Array(n);
      for (let k = 0; k < n; k++) column[k] = V[k][j];
      columns.push(column);
    }
    diagonalize(columns, d, e, n);
    return { values: d, columns: columns };
  }

  function tridiagonalize(V, d, e, n) {
    householderReduce(V, d, e, n);
    accumulate(V, d, e, n);
  }

  // tred2's reduction: row by row from the last, the Householder vector of step i is left in
  // column i of V (rows 0 to i - 1) and its h in d[i]; the diagonal stays on V's, e[i] is the
  // subdiagonal entry (i, i - 1).
  function householderReduce(V, d, e, n) {
    for (let j = 0; j < n; j++) d[j] = V[n - 1][j];
    for (let i = n - 1; i > 0; i--) {
      let scale = 0, h = 0;
      for (let k = 0; k < i; k++) scale += Math.abs(d[k]);
      if (scale === 0) {
        e[i] = d[i - 1];
        for (let j = 0; j < i; j++) { d[j] = V[i - 1][j]; V[i][j] = 0; V[j][i] = 0; }
      } else {
        for (let k = 0; k < i; k++) { d[k] /= scale; h += d[k] * d[k]; }
        let f = d[i - 1];
        let g = Math.sqrt(h);
        if (f > 0) g = -g;
        e[i] = scale * g;
        h -= f * g;
        d[i - 1] = f - g;
        for (let j = 0; j < i; j++) e[j] = 0;
        for (let j = 0; j < i; j++) {
          f = d[j];
          V[j][i] = f;
          g = e[j] + V[j][j] * f;
          for (let k = j + 1; k <= i - 1; k++) { g += V[k][j] * d[k]; e[k] += V[k][j] * f; }
          e[j] = g;
        }
        f = 0;
        for (let j = 0; j < i; j++) { e[j] /= h; f += e[j] * d[j]; }
        const hh = f / (h + h);
        for (let j = 0; j < i; j++) e[j] -= hh * d[j];
        for (let j = 0; j < i; j++) {
          f = d[j];
          g = e[j];
          for (let k = j; k <= i - 1; k++) V[k][j] -= f * e[k] + g * d[k];
          d[j] = V[i - 1][j];
          V[i][j] = 0;
        }
      }
      d[i] = h;
    }
  }

  // tred2's accumulation of the reflectors into V, the diagonal moved to d.
  function accumulate(V, d, e, n) {
    for (let i = 0; i < n - 1; i++) {
      V[n - 1][i] = V[i][i];
      V[i][i] = 1;
      const h = d[i + 1];
      if (h !== 0) {
        for (let k = 0; k <= i; k++) d[k] = V[k][i + 1] / h;
        for (let j = 0; j <= i; j++) {
          let g = 0;
          for (let k = 0; k <= i; k++) g += V[k][i + 1] * V[k][j];
          for (let k = 0; k <= i; k++) V[k][j] -= g * d[k];
        }
      }
      for (let k = 0; k <= i; k++) V[k][i + 1] = 0;
    }
    for (let j = 0; j < n; j++) { d[j] = V[n - 1][j]; V[n - 1][j] = 0; }
    V[n - 1][n - 1] = 1;
    e[0] = 0;
  }

  function diagonalize(Z, d, e, n) {
    for (let i = 1; i < n; i++) e[i - 1] = e[i];
    e[n - 1] = 0;
    let f = 0, tst1 = 0;
    const eps = Math.pow(2, -52);
    for (let l = 0; l < n; l++) {
      tst1 = Math.max(tst1, Math.abs(d[l]) + Math.abs(e[l]));
      let m = l;
      while (m < n) {
        if (Math.abs(e[m]) <= eps * tst1) break;
        m++;
      }
      if (m > l) {
        let iterations = 0;
        do {
          if (++iterations > 100) throw new DesignError("the eigenvalue solver did not converge");
          let g = d[l];
          let p = (d[l + 1] - g) / (2 * e[l]);
          let r = Math.hypot(p, 1);
          if (p < 0) r = -r;
          d[l] = e[l] / (p + r);
          d[l + 1] = e[l] * (p + r);
          const dl1 = d[l + 1];
          let h = g - d[l];
          for (let i = l + 2; i < n; i++) d[i] -= h;
          f += h;
          p = d[m];
          let c = 1, c2 = 1, c3 = 1, s = 0, s2 = 0;
          const el1 = e[l + 1];
          for (let i = m - 1; i >= l; i--) {
            c3 = c2;
            c2 = c;
            s2 = s;
            g = c * e[i];
            h = c * p;
            r = Math.hypot(p, e[i]);
            e[i + 1] = s * r;
            s = e[i] / r;
            c = p / r;
            p = c * d[i] - s * g;
            d[i + 1] = h + s * (c * g + s * d[i]);
            if (Z === null) continue;
            const left = Z[i], right = Z[i + 1];
            for (let k = 0; k < n; k++) {
              h = right[k];
              right[k] = s * left[k] + c * h;
              left[k] = c * left[k] - s * h;
            }
          }
          p = -s * s2 * c3 * el1 * e[l] / dl1;
          e[l] = s * p;
          d[l] = c * p;
        } while (Math.abs(e[l]) > eps * tst1);
      }
      d[l] += f;
      e[l] = 0;
    }
    for (let i = 0; i < n - 1; i++) {
      let k = i, p = d[i];
      for (let j = i + 1; j < n; j++) if (d[j] < p) { k = j; p = d[j]; }
      if (k !== i) {
        d[k] = d[i];
        d[i] = p;
        if (Z !== null) { const t = Z[i]; Z[i] = Z[k]; Z[k] = t; }
      }
    }
  }

  // The unit eigenvector of the largest eigenvalue, its largest entry positive (gnome._engine).
  // Householder tridiagonalisation (the reflectors kept, not multiplied out), the eigenvalues of
  // the tridiagonal matrix by implicit QL, the eigenvector of the largest by inverse iteration
  // (as LAPACK's dstein), and the reflectors applied to it: a third of a full decomposition.
  function topEigenvector(A, n) {
    const direction = new Float64Array(n);
    if (n === 1) {
      direction[0] = 1;
      return direction;
    }
    const V = [];
    for (let i = 0; i < n; i++) V.push(Float64Array.from(A.subarray(i * n, (i + 1) * n)));
    const d = new Float64Array(n), e = new Float64Array(n);
    householderReduce(V, d, e, n);
    const diagonal = new Float64Array(n), lower = new Float64Array(n - 1);
    for (let i = 0; i < n; i++) diagonal[i] = V[i][i];
    for (let i = 1; i < n; i++) lower[i - 1] = e[i];
    const values = Float64Array.from(diagonal), work = new Float64Array(n);
    for (let i = 1; i < n; i++) work[i] = e[i];
    diagonalize(null, values, work, n);
    const vector = tridiagonalEigenvector(diagonal, lower, values[n - 1]);
    // Q y with Q = R_(n-1) ... R_1, R_c = I - u u^T / h on rows 0..c-1 (u: column c of V).
    for (let c = 1; c < n; c++) {
      const h = d[c];
      if (h === 0) continue;
      let weight = 0;
      for (let k = 0; k < c; k++) weight += V[k][c] * vector[k];
      weight /= h;
      for (let k = 0; k < c; k++) vector[k] -= weight * V[k][c];
    }
    let norm = 0;
    for (let a = 0; a < n; a++) norm += vector[a] * vector[a];
    norm = Math.sqrt(norm);
    for (let a = 0; a < n; a++) direction[a] = vector[a] / norm;
    let largest = 0;
    for (let a = 1; a < n; a++) if (Math.abs(direction[a]) > Math.abs(direction[largest])) largest = a;
    if (direction[largest] < 0) for (let a = 0; a < n; a++) direction[a] = -direction[a];
    return direction;
  }

  // The unit eigenvector of the symmetric tridiagonal matrix (diagonal, lower) for its
  // eigenvalue `value`: three steps of inverse iteration, each solving (T - value I) y = x by
  // Gaussian elimination with partial pivoting (LAPACK's dgttrf/dgttrs); a zero pivot becomes
  // a rounding-size one, as dstein does.
  function tridiagonalEigenvector(diagonal, lower, value) {
    const n = diagonal.length;
    let norm = 0;
    for (let i = 0; i < n; i++) norm = Math.max(norm, Math.abs(diagonal[i]) + (i ? Math.abs(lower[i - 1]) : 0) + (i < n - 1 ? Math.abs(lower[i]) : 0));
    const tiny = Math.max(norm, Number.MIN_VALUE) * Math.pow(2, -52);
    const main = new Float64Array(n), sub = Float64Array.from(lower), upper = Float64Array.from(lower);
    const upper2 = new Float64Array(Math.max(n - 2, 0)), swapped = new Uint8Array(n);
    for (let i = 0; i < n; i++) main[i] = diagonal[i] - value;
    for (let i = 0; i < n - 1; i++) {
      if (Math.abs(main[i]) >= Math.abs(sub[i])) {
        if (main[i] === 0) main[i] = tiny;
        const factor = sub[i] / main[i];
        sub[i] = factor;
        main[i + 1] -= factor * upper[i];
        if (i < n - 2) upper2[i] = 0;
      } else {
        const factor = main[i] / sub[i];
        main[i] = sub[i];
        sub[i] = factor;
        const kept = upper[i];
        upper[i] = main[i + 1];
        main[i + 1] = kept - factor * main[i + 1];
        if (i < n - 2) {
          upper2[i] = upper[i + 1];
          upper[i + 1] = -factor * upper[i + 1];
        }
        swapped[i] = 1;
      }
    }
    if (main[n - 1] === 0) main[n - 1] = tiny;
    let y = new Float64Array(n).fill(1 / Math.sqrt(n));
    for (let step = 0; step < 3; step++) {
      const x = Float64Array.from(y);
      for (let i = 0; i < n - 1; i++) {
        if (swapped[i]) {
          const kept = x[i];
          x[i] = x[i + 1];
          x[i + 1] = kept - sub[i] * x[i + 1];
        } else {
          x[i + 1] -= sub[i] * x[i];
        }
      }
      for (let i = n - 1; i >= 0; i--) {
        let entry = x[i];
        if (i < n - 1) entry -= upper[i] * x[i + 1];
        if (i < n - 2) entry -= upper2[i] * x[i + 2];
        x[i] = entry / main[i];
      }
      let size = 0;
      for (let i = 0; i < n; i++) size = Math.max(size, Math.abs(x[i]));
      for (let i = 0; i < n; i++) x[i] /= size;
      y = x;
    }
    return y;
  }

  function dot(a, b) {
    let sum = 0;
    for (let i = 0; i < a.length; i++) sum += a[i] * b[i];
    return sum;
  }

  // Classical Gram-Schmidt with one reorthogonalisation of rows Q (in place), as
  // gnome._kernels.orthonormal_rows: returns upper triangular T (m x m rows) with rows = T^T Q.
  function orthonormalRows(Q) {
    const m = Q.length;
    const T = [];
    for (let j = 0; j < m; j++) T.push(new Float64Array(m));
    const weights = new Float64Array(m);
    for (let j = 0; j < m; j++) {
      const vector = Q[j];
      for (let pass = 0; pass < (j ? 2 : 0); pass++) {
        for (let r = 0; r < j; r++) { weights[r] = dot(Q[r], vector); T[r][j] += weights[r]; }
        for (let r = 0; r < j; r++) {
          const row = Q[r], weight = weights[r];
          for (let i = 0; i < vector.length; i++) vector[i] -= weight * row[i];
        }
      }
      const norm = Math.sqrt(dot(vector, vector));
      T[j][j] = norm;
      const inverse = 1 / norm;
      for (let i = 0; i < vector.length; i++) vector[i] *= inverse;
    }
    return T;
  }

  function isFullRank(T) {
    let largest = 0;
    for (let j = 0; j < T.length; j++) {
      for (let r = 0; r < T.length; r++) if (!Number.isFinite(T[r][j])) return false;
      largest = Math.max(largest, Math.abs(T[j][j]));
    }
    for (let j = 0; j < T.length; j++) if (!(Math.abs(T[j][j]) > RANK_TOLERANCE * largest)) return false;
    return true;
  }

  // T^-1 M for upper triangular T by back substitution; M is m rows of nVars.
  function solveUpper(T, M) {
    const m = T.length;
    const out = [];
    for (let i = 0; i < m; i++) out.push(null);
    for (let i = m - 1; i >= 0; i--) {
      const row = Float64Array.from(M[i]);
      for (let j = i + 1; j < m; j++) {
        const weight = T[i][j], other = out[j];
        for (let v = 0; v < row.length; v++) row[v] -= weight * other[v];
      }
      for (let v = 0; v < row.length; v++) row[v] /= T[i][i];
      out[i] = row;
    }
    return out;
  }

  // ---------------------------------------------------------------- one component
  function DesignError(message) { this.message = message; }

  function noVariance(columns) {
    const where = columns.length === nVars ? "all columns" : "the guide's columns";
    return new DesignError(where + " have no variance left in the residual (constant, or fully explained by earlier components)");
  }

  // The component of guide columns `columns` on the residual (R, C, remaining) at `degree`:
  // direction, score, its polynomial basis and the least squares of all columns on it.
  function fitComponent(residual, columns, degree) {
    const R = residual.R, g = columns.length, m = degree + 1;
    const started = performance.now();
    let guideCross;
    if (g === nVars) {
      guideCross = residual.C;
    } else {
      guideCross = new Float64Array(g * g);
      for (let i = 0; i < nFrames; i++) {
        const row = i * nVars;
        for (let a = 0; a < g; a++) {
          const value = R[row + columns[a]];
          for (let b = a; b < g; b++) guideCross[a * g + b] += value * R[row + columns[b]];
        }
      }
      mirror(guideCross, g);
    }
    let trace = 0;
    for (let a = 0; a < g; a++) trace += guideCross[a * g + a];
    if (trace <= floor) throw noVariance(columns);
    const direction = topEigenvector(guideCross, g);
    const scores = new Float64Array(nFrames);
    for (let i = 0; i < nFrames; i++) {
      const row = i * nVars;
      let s = 0;
      for (let a = 0; a < g; a++) s += direction[a] * R[row + columns[a]];
      scores[i] = s;
    }
    let sum = 0, low = Infinity, high = -Infinity;
    for (let i = 0; i < nFrames; i++) { sum += scores[i]; low = Math.min(low, scores[i]); high = Math.max(high, scores[i]); }
    const scoreMean = sum / nFrames;
    let squares = 0;
    for (let i = 0; i < nFrames; i++) squares += (scores[i] - scoreMean) * (scores[i] - scoreMean);
    const scoreStd = Math.sqrt(squares / nFrames);
    if (!(scoreStd > Math.sqrt(floor / nFrames))) throw new DesignError("its score has no variance");
    // The monomials [1, z, ..., z^degree] of the standardized score, as rows, made orthonormal.
    const Q = [];
    for (let j = 0; j < m; j++) Q.push(new Float64Array(nFrames));
    for (let i = 0; i < nFrames; i++) {
      const z = (scores[i] - scoreMean) / scoreStd;
      let power = 1;
      for (let j = 0; j < m; j++) { Q[j][i] = power; power *= z; }
    }
    const T = orthonormalRows(Q);
    if (!isFullRank(T)) {
      throw new DesignError("its score takes fewer than " + m + " distinct values, too few for a degree-" + degree + " polynomial");
    }
    // M = Q R, the projection of every column on the basis.
    const M = [];
    for (let j = 0; j < m; j++) M.push(new Float64Array(nVars));
    for (let i = 0; i < nFrames; i++) {
      const row = i * nVars;
      for (let j = 0; j < m; j++) {
        const q = Q[j][i], out = M[j];
        for (let v = 0; v < nVars; v++) out[v] += q * R[row + v];
      }
    }
    let explained = 0;
    for (let j = 0; j < m; j++) explained += dot(M[j], M[j]);
    const coefficients = solveUpper(T, M);
    const component = {
      columns: Array.from(columns),
      degree: degree,
      direction: direction,
      scores: scores,
      scoreMean: scoreMean,
      scoreStd: scoreStd,
      scoreMin: low,
      scoreMax: high,
      coefficients: coefficients,
      Q: Q,
      M: M,
      explained: explained,
      before: residual.remaining,
      remaining: residual.remaining - explained,
      markerError: markerErrorAfter(R, Q, M),
    };
    component.milliseconds = performance.now() - started;
    return component;
  }

  // Mean over frames and markers of the Euclidean norm of each marker's residual R - Q^T M.
  function markerErrorAfter(R, Q, M) {
    const m = Q.length;
    const rest = new Float64Array(nVars);
    let sum = 0;
    for (let i = 0; i < nFrames; i++) {
      const row = i * nVars;
      for (let v = 0; v < nVars; v++) rest[v] = R[row + v];
      for (let j = 0; j < m; j++) {
        const q = Q[j][i], projection = M[j];
        for (let v = 0; v < nVars; v++) rest[v] -= q * projection[v];
      }
      for (let k = 0; k < nMarkers; k++) {
        let squares = 0;
        for (let a = 0; a < nDims; a++) squares += rest[k * nDims + a] * rest[k * nDims + a];
        sum += Math.sqrt(squares);
      }
    }
    return sum / (nFrames * nMarkers);
  }

  // Subtract a fitted component from the residual: R -= Q^T M, C -= M^T M.
  function subtract(residual, component) {
    const R = residual.R, C = residual.C, Q = component.Q, M = component.M, m = Q.length;
    for (let i = 0; i < nFrames; i++) {
      const row = i * nVars;
      for (let j = 0; j < m; j++) {
        const q = Q[j][i], projection = M[j];
        for (let v = 0; v < nVars; v++) R[row + v] -= q * projection[v];
      }
    }
    for (let j = 0; j < m; j++) {
      const projection = M[j];
      for (let a = 0; a < nVars; a++) {
        const value = projection[a];
        const out = a * nVars;
        for (let b = a; b < nVars; b++) C[out + b] -= value * projection[b];
      }
    }
    mirror(C, nVars);
    residual.remaining = component.remaining;
  }

  function freshResidual() {
    return { R: Float64Array.from(X0), C: Float64Array.from(C0), remaining: total };
  }

  function measures(component) {
    return {
      component_variance: component.explained / total,
      relative_variance: component.explained / component.before,
      variance_explained: 1 - component.remaining / total,
      mean_marker_error_mm: component.markerError,
    };
  }

  // ---------------------------------------------------------------- plain PCA, for the table
  const pca = (function () {
    const eigen = symmetricEigen(C0, nVars);
    return { values: eigen.values, columns: eigen.columns, residual: null, measured: [] };
  })();

  // Variance explained and mean marker error of plain PCA with k components (cached).
  function pcaMeasures(k) {
    const rank = Math.min(nVars, nFrames - 1);
    if (k > rank) return null;
    if (pca.residual === null) pca.residual = Float64Array.from(X0);
    while (pca.measured.length < k) {
      const index = nVars - 1 - pca.measured.length;
      const vector = pca.columns[index];
      const R = pca.residual;
      let sum = 0;
      for (let i = 0; i < nFrames; i++) {
        const row = i * nVars;
        let s = 0;
        for (let v = 0; v < nVars; v++) s += R[row + v] * vector[v];
        for (let v = 0; v < nVars; v++) R[row + v] -= s * vector[v];
        for (let marker = 0; marker < nMarkers; marker++) {
          let squares = 0;
          for (let a = 0; a < nDims; a++) squares += R[row + marker * nDims + a] * R[row + marker * nDims + a];
          sum += Math.sqrt(squares);
        }
      }
      let kept = 0;
      for (let j = 0; j <= pca.measured.length; j++) kept += pca.values[nVars - 1 - j];
      pca.measured.push({ variance_explained: kept / total, mean_marker_error_mm: sum / (nFrames * nMarkers) });
    }
    return pca.measured[k - 1];
  }

  return {
    mean: mean,
    total: total,
    allColumns: ALL_COLUMNS,
    DesignError: DesignError,
    fitComponent: fitComponent,
    subtract: subtract,
    freshResidual: freshResidual,
    measures: measures,
    pcaMeasures: pcaMeasures,
  };
}
