// The guide designer's controls and drawing (gnome/designer.py); the numbers come from
// designEngine (designer_engine.js). The page puts both inside one function, in strict mode.
  function embedded(id) { return JSON.parse(document.getElementById(id).textContent); }
  const view = embedded("gnome-designer-view");
  const packed = embedded("gnome-designer-data");
  const markers = view.markers;
  const nMarkers = markers.length;
  const nDims = view.n_dims;
  const nVars = nMarkers * nDims;
  const nFrames = view.n_frames;
  const LETTERS = view.axis_letters;
  const DEGREE_NAMES = { 1: "linear", 2: "quadratic", 3: "cubic", 4: "quartic", 5: "quintic" };

  if (view.limited || packed === null) {
    window.gnomeDesigner = { state: function () { return { limited: true, step: 0 }; } };
    return;
  }
  document.getElementById("designer").hidden = false;

  // ---------------------------------------------------------------- the data
  function decodeFrames(text) {
    const binary = atob(text);
    const bytes = new Uint8Array(binary.length);
    for (let i = 0; i < binary.length; i++) bytes[i] = binary.charCodeAt(i);
    if (bytes.length !== nFrames * nVars * 8) {
      throw new Error("the embedded frames hold " + bytes.length + " bytes, expected " + nFrames * nVars * 8);
    }
    const values = new Float64Array(nFrames * nVars);
    const reader = new DataView(bytes.buffer);
    for (let i = 0; i < values.length; i++) values[i] = reader.getFloat64(8 * i, true);
    return values;
  }

  const X = decodeFrames(packed);
  const engine = designEngine(X, nFrames, nMarkers, nDims);
  const { mean, total, DesignError, fitComponent, subtract, freshResidual, measures, pcaMeasures } = engine;
  const ALL_COLUMNS = engine.allColumns;

  // ---------------------------------------------------------------- guides
  // Column indices of a guide, as gnome.model.guide_columns: marker by marker, axis by axis.
  function guideColumns(guide) {
    const columns = [];
    for (const name of guide.markers) {
      const position = markers.indexOf(name);
      if (position < 0) throw new DesignError("marker " + JSON.stringify(name) + " is not in the data");
      for (const letter of guide.axes) columns.push(position * nDims + LETTERS.indexOf(letter));
    }
    return columns;
  }

  function copyGuide(guide) {
    return { name: guide.name, markers: guide.markers.slice(), axes: guide.axes };
  }

  // ---------------------------------------------------------------- the design
  let degree = view.degree;
  let residual = freshResidual();
  let steps = [];           // accepted: {guide, component, plain}
  let plain = null;         // the plain component of the current residual
  let candidate = null;     // the guided component of the current guide
  let guide = { name: "", markers: [], axes: LETTERS };
  let queue = [];           // guides of a guide set still to replay
  let replaying = null;     // the name of that guide set
  let message = { text: "", error: false };

  function say(text, error) { message = { text: text, error: Boolean(error) }; }

  function describe(error) {
    if (error instanceof DesignError) return error.message;
    throw error;
  }

  // The residual after `guides` at `degree`, fitted anew from the data (steps are never patched).
  function replayGuides(guides, atDegree) {
    const fresh = freshResidual();
    const fitted = [];
    for (let k = 0; k < guides.length; k++) {
      let component, plainComponent = null;
      try {
        plainComponent = fitComponent(fresh, ALL_COLUMNS, atDegree);
      } catch (error) {
        describe(error);
      }
      try {
        component = fitComponent(fresh, guideColumns(guides[k]), atDegree);
      } catch (error) {
        throw new DesignError("component " + (k + 1) + " (" + guides[k].name + "): " + describe(error));
      }
      subtract(fresh, component);
      fitted.push({ guide: copyGuide(guides[k]), component: component, plain: plainComponent });
    }
    return { residual: fresh, steps: fitted };
  }

  function refit() {
    plain = null;
    candidate = null;
    try {
      plain = fitComponent(residual, ALL_COLUMNS, degree);
    } catch (error) {
      say("No plain component is left: " + describe(error), true);
    }
    if (guide.markers.length) {
      try {
        candidate = fitComponent(residual, guideColumns(guide), degree);
      } catch (error) {
        say("The guide " + guide.markers.join(", ") + " gives no component: " + describe(error), true);
      }
    }
  }

  function nextFromQueue() {
    if (queue.length) {
      guide = copyGuide(queue[0]);
    } else {
      guide = { name: "", markers: [], axes: LETTERS };
      if (replaying !== null) {
        say("Guide set " + JSON.stringify(replaying) + " replayed: " + steps.length + " components.", false);
        replaying = null;
      }
    }
  }

  function accept() {
    if (!candidate) {
      say("Select the markers of a guide first: there is no guided component to accept.", true);
      update(false);
      return false;
    }
    const name = guide.name.trim() || "c" + (steps.length + 1);
    steps.push({ guide: { name: name, markers: guide.markers.slice(), axes: guide.axes }, component: candidate, plain: plain });
    subtract(residual, candidate);
    if (queue.length) queue.shift();
    say("Accepted component " + steps.length + " (" + name + ").", false);
    nextFromQueue();
    update(true);
    return true;
  }

  function undo() {
    if (!steps.length) {
      say("Nothing to undo.", true);
      update(false);
      return;
    }
    const last = steps[steps.length - 1];
    const replayed = replayGuides(steps.slice(0, -1).map(function (s) { return s.guide; }), degree);
    residual = replayed.residual;
    steps = replayed.steps;
    if (replaying !== null) queue.unshift(copyGuide(last.guide));
    guide = copyGuide(last.guide);
    say("Undid component " + (steps.length + 1) + " (" + last.guide.name + ").", false);
    update(true);
  }

  function setDegree(next) {
    next = Number(next);
    if (next === degree) return;
    try {
      const replayed = replayGuides(steps.map(function (s) { return s.guide; }), next);
      residual = replayed.residual;
      steps = replayed.steps;
      degree = next;
      say("Degree " + next + " (" + DEGREE_NAMES[next] + "): " + steps.length + " accepted components refitted.", false);
    } catch (error) {
      say("Degree " + next + " does not fit this design: " + describe(error), true);
    }
    update(true);
  }

  function toggleMarker(name) {
    const at = guide.markers.indexOf(name);
    if (at >= 0) guide.markers.splice(at, 1); else guide.markers.push(name);
    say("", false);
    update(true);
  }

  function setAxes(letters) {
    guide.axes = letters;
    say("", false);
    update(true);
  }

  function startReplay(index) {
    const option = view.guide_sets[index];
    if (!option) return;
    if (option.problem) {
      say("Guide set " + JSON.stringify(option.name) + " cannot be replayed: " + option.problem, true);
      update(false);
      return;
    }
    residual = freshResidual();
    steps = [];
    replaying = option.name;
    queue = option.components.map(copyGuide);
    nextFromQueue();
    say("Replaying guide set " + JSON.stringify(option.name) + ": " + queue.length + " steps; Accept takes each.", false);
    update(true);
  }

  function replayAll(index) {
    startReplay(index);
    while (queue.length && replaying !== null) {
      if (!accept()) break;
    }
  }

  // ---------------------------------------------------------------- decoding, as Model._basis
  function basisRow(component, score) {
    const z = (score - component.scoreMean) / component.scoreStd;
    const low = (component.scoreMin - component.scoreMean) / component.scoreStd;
    const high = (component.scoreMax - component.scoreMean) / component.scoreStd;
    const clipped = Math.min(Math.max(z, low), high);
    const row = new Float64Array(component.degree + 1);
    row[0] = 1;
    for (let j = 1; j <= component.degree; j++) row[j] = j === 1 ? clipped : row[j - 1] * clipped;
    row[1] = z;
    return row;
  }

  function addComponent(flat, component, score) {
    const row = basisRow(component, score);
    for (let j = 0; j < row.length; j++) {
      const weight = row[j], coefficients = component.coefficients[j];
      for (let v = 0; v < nVars; v++) flat[v] += weight * coefficients[v];
    }
  }

  // Model.inverse_transform of every accepted score zero and, after them, `component` at `score`.
  let neutralCache = null;
  function neutralFlat() {
    if (neutralCache === null) {
      neutralCache = Float64Array.from(mean);
      for (const step of steps) addComponent(neutralCache, step.component, 0);
    }
    return neutralCache;
  }

  function positionsOf(flat) {
    const points = [];
    for (let k = 0; k < nMarkers; k++) points.push(Array.from(flat.subarray(k * nDims, (k + 1) * nDims)));
    return points;
  }

  function decodeAt(component, score) {
    const flat = Float64Array.from(neutralFlat());
    if (component) addComponent(flat, component, score);
    return positionsOf(flat);
  }

  // The markers that move most between the component's extremes, largest first.
  function movers(component, count) {
    const low = decodeAt(component, component.scoreMin), high = decodeAt(component, component.scoreMax);
    const moved = low.map(function (point, k) {
      let squares = 0;
      for (let a = 0; a < nDims; a++) squares += (high[k][a] - point[a]) * (high[k][a] - point[a]);
      return [Math.sqrt(squares), k];
    });
    moved.sort(function (a, b) { return b[0] - a[0] || a[1] - b[1]; });
    return moved.slice(0, count).map(function (entry) { return markers[entry[1]] + " " + entry[0].toFixed(1) + " mm"; });
  }

  // ---------------------------------------------------------------- drawing
  const PANEL_HEIGHT = 260;
  const HIT_RADIUS = 9;
  const bounds = view.bounds;
  const vertical = bounds[nDims - 1];
  const scale = PANEL_HEIGHT / (vertical[1] - vertical[0]);
  const edges = (function () {
    const seen = new Set(), list = [];
    for (const t of view.triangles) {
      for (const [a, b] of [[t[0], t[1]], [t[1], t[2]], [t[0], t[2]]]) {
        const i = Math.min(a, b), j = Math.max(a, b);
        if (!seen.has(i * nMarkers + j)) { seen.add(i * nMarkers + j); list.push([i, j]); }
      }
    }
    return list;
  })();

  function makePanels(kind) {
    return view.panels.map(function (panel) {
      const figure = document.createElement("figure");
      const canvas = document.createElement("canvas");
      const horizontal = bounds[panel.axes[0]];
      const width = Math.round((horizontal[1] - horizontal[0]) * scale);
      const ratio = window.devicePixelRatio || 1;
      canvas.id = "view-" + kind + "-" + panel.id;
      canvas.style.width = width + "px";
      canvas.style.height = PANEL_HEIGHT + "px";
      canvas.width = Math.round(width * ratio);
      canvas.height = Math.round(PANEL_HEIGHT * ratio);
      canvas.setAttribute("role", "img");
      canvas.setAttribute("aria-label", kind + " component, " + panel.title + " view; click a marker to add it to the guide");
      const caption = document.createElement("figcaption");
      caption.textContent = panel.title + ": " + panel.labels[0] + " across, " + panel.labels[1] + " up";
      figure.style.width = width + 2 + "px";
      figure.appendChild(canvas);
      figure.appendChild(caption);
      document.getElementById("views-" + kind).appendChild(figure);
      const context = canvas.getContext("2d");
      context.scale(ratio, ratio);
      const built = { id: canvas.id, axes: panel.axes, canvas: canvas, context: context, width: width };
      canvas.addEventListener("click", function (event) {
        const hit = nearestMarker(built, event.offsetX, event.offsetY);
        if (hit !== null) toggleMarker(markers[hit]);
      });
      return built;
    });
  }

  function toPixel(panel, point) {
    const h = bounds[panel.axes[0]], v = bounds[panel.axes[1]];
    return [(point[panel.axes[0]] - h[0]) * scale, PANEL_HEIGHT - (point[panel.axes[1]] - v[0]) * scale];
  }

  function nearestMarker(panel, x, y) {
    const neutral = positionsOf(neutralFlat());
    let best = null, distance = HIT_RADIUS;
    neutral.forEach(function (point, k) {
      const p = toPixel(panel, point);
      const d = Math.hypot(p[0] - x, p[1] - y);
      if (d <= distance) { best = k; distance = d; }
    });
    return best;
  }

  function drawMesh(g, panel, points, color, width) {
    g.strokeStyle = color;
    g.lineWidth = width;
    g.beginPath();
    for (const [i, j] of edges) {
      const a = toPixel(panel, points[i]), b = toPixel(panel, points[j]);
      g.moveTo(a[0], a[1]);
      g.lineTo(b[0], b[1]);
    }
    g.stroke();
  }

  function drawPanel(panel, points, color, guideMarkers) {
    const g = panel.context;
    const neutral = positionsOf(neutralFlat());
    g.clearRect(0, 0, panel.width, PANEL_HEIGHT);
    drawMesh(g, panel, neutral, "#D0D0D0", 1);
    g.strokeStyle = "#888888";
    g.lineWidth = 1;
    for (const point of neutral) {
      const p = toPixel(panel, point);
      g.beginPath();
      g.arc(p[0], p[1], 4, 0, 2 * Math.PI);
      g.stroke();
    }
    g.strokeStyle = "#CC79A7";
    g.lineWidth = 2.5;
    for (const name of guideMarkers) {
      const p = toPixel(panel, neutral[markers.indexOf(name)]);
      g.beginPath();
      g.arc(p[0], p[1], 6.5, 0, 2 * Math.PI);
      g.stroke();
    }
    if (!points) return;
    drawMesh(g, panel, points, color, 1.4);
    g.fillStyle = "#0072B2";
    for (const point of points) {
      const p = toPixel(panel, point);
      g.beginPath();
      g.arc(p[0], p[1], 2.4, 0, 2 * Math.PI);
      g.fill();
    }
  }

  const panels = { plain: makePanels("plain"), guided: makePanels("guided") };
  let phase = 0, paused = false, drawn = { plain: null, guided: null };
  const PERIOD_MS = 2400;

  function scoreAt(component, at) { return component.scoreMin + at * (component.scoreMax - component.scoreMin); }

  function draw() {
    drawn = {
      plain: plain ? decodeAt(plain, scoreAt(plain, phase)) : null,
      guided: candidate ? decodeAt(candidate, scoreAt(candidate, phase)) : null,
    };
    for (const panel of panels.plain) drawPanel(panel, drawn.plain, "#D55E00", guide.markers);
    for (const panel of panels.guided) drawPanel(panel, drawn.guided, "#009E73", guide.markers);
  }

  function tick(now) {
    if (!paused) {
      phase = 0.5 - 0.5 * Math.cos(2 * Math.PI * (now % PERIOD_MS) / PERIOD_MS);
      draw();
    }
    requestAnimationFrame(tick);
  }

  // ---------------------------------------------------------------- the controls
  const element = function (id) { return document.getElementById(id); };
  const nameInput = element("component-name");
  const degreeSelect = element("degree");
  const setSelect = element("guide-set");
  const setName = element("set-name");
  const exportArea = element("export");
  const download = element("download");
  const axisBoxes = [];

  for (let d = 1; d <= view.max_degree; d++) {
    const option = document.createElement("option");
    option.value = String(d);
    option.textContent = DEGREE_NAMES[d] + " (" + d + ")";
    degreeSelect.appendChild(option);
  }
  const AXIS_NAMES = { x: "x lateral", y: "y anterior", z: "z vertical" };
  for (const letter of LETTERS) {
    const label = document.createElement("label");
    const box = document.createElement("input");
    box.type = "checkbox";
    box.id = "axis-" + letter;
    box.value = letter;
    label.appendChild(box);
    label.appendChild(document.createTextNode(" " + AXIS_NAMES[letter]));
    element("axes").appendChild(label);
    axisBoxes.push(box);
    box.addEventListener("change", function () {
      const letters = axisBoxes.filter(function (b) { return b.checked; }).map(function (b) { return b.value; }).join("");
      if (!letters) {
        box.checked = true;
        say("A guide needs at least one axis.", true);
        update(false);
        return;
      }
      setAxes(letters);
    });
  }
  view.guide_sets.forEach(function (option, index) {
    const item = document.createElement("option");
    item.value = String(index);
    item.textContent = option.name + " (" + option.components.length + " components" +
      (option.problem ? "; not in these data" : "") + ")";
    if (option.problem) item.title = option.problem;
    setSelect.appendChild(item);
  });
  if (!view.guide_sets.length) {
    const item = document.createElement("option");
    item.textContent = "(the configuration has no guide sets)";
    setSelect.appendChild(item);
    setSelect.disabled = true;
    element("replay").disabled = true;
    element("replay-all").disabled = true;
  }
  setName.value = view.guide_set_name;
  const markerSelect = element("add-marker");
  markers.forEach(function (name, index) {
    const item = document.createElement("option");
    item.value = String(index);
    item.textContent = name;
    markerSelect.appendChild(item);
  });
  markerSelect.addEventListener("change", function () {
    if (markerSelect.value !== "") toggleMarker(markers[Number(markerSelect.value)]);
    markerSelect.value = "";
  });

  nameInput.addEventListener("input", function () { guide.name = nameInput.value; });
  degreeSelect.addEventListener("change", function () { setDegree(degreeSelect.value); });
  element("accept").addEventListener("click", accept);
  element("undo").addEventListener("click", undo);
  element("clear").addEventListener("click", function () { guide.markers = []; say("", false); update(true); });
  element("pause").addEventListener("click", function () { paused = !paused; update(false); });
  element("replay").addEventListener("click", function () { startReplay(Number(setSelect.value)); });
  element("replay-all").addEventListener("click", function () { replayAll(Number(setSelect.value)); });
  element("export-yaml").addEventListener("click", function () { offer(exportYaml(), "yaml"); });
  element("export-session").addEventListener("click", function () { offer(exportSession(), "json"); });

  function offer(text, extension) {
    if (text === null) return;
    exportArea.value = text;
    if (download.href) URL.revokeObjectURL(download.href);
    download.href = URL.createObjectURL(new Blob([text], { type: extension === "json" ? "application/json" : "text/yaml" }));
    download.download = guideSetName() + (extension === "json" ? "-session.json" : ".yaml");
    download.textContent = "Download " + download.download;
    download.hidden = false;
  }

  function percent(value) { return (100 * value).toFixed(2) + " %"; }

  function measuresText(component, kind) {
    if (!component) return kind === "plain" ? "" : "Click the markers of a guide on either face.";
    const m = measures(component);
    return "Explains " + percent(m.relative_variance) + " of the remaining variance (" +
      percent(m.component_variance) + " of the total; " + percent(m.variance_explained) +
      " with the accepted components); mean marker error after it " + m.mean_marker_error_mm.toFixed(3) +
      " mm. Moves most: " + movers(component, 3).join(", ") + ". Score " + component.scoreMin.toFixed(2) +
      " to " + component.scoreMax.toFixed(2) + " mm, fitted in " + component.milliseconds.toFixed(0) + " ms.";
  }

  function cell(row, text, className) {
    const td = document.createElement("td");
    td.textContent = text;
    if (className) td.className = className;
    row.appendChild(td);
  }

  function guideText(g) {
    return g.markers.join(", ") + (g.axes === LETTERS ? "" : " (" + g.axes + ")");
  }

  function tableRows() {
    const rows = steps.map(function (step, k) {
      return { k: k + 1, guide: step.guide, measures: measures(step.component), candidate: false };
    });
    if (candidate) {
      rows.push({ k: steps.length + 1, guide: { name: guide.name.trim() || "c" + (steps.length + 1), markers: guide.markers, axes: guide.axes },
        measures: measures(candidate), candidate: true });
    }
    return rows.map(function (row) {
      const plainPca = pcaMeasures(row.k);
      return Object.assign(row, { pca: plainPca });
    });
  }

  function renderTable() {
    const body = element("design-rows");
    body.textContent = "";
    for (const row of tableRows()) {
      const tr = document.createElement("tr");
      if (row.candidate) tr.className = "candidate";
      cell(tr, String(row.k));
      cell(tr, row.guide.name, "text");
      cell(tr, guideText(row.guide), "text");
      cell(tr, percent(row.measures.component_variance));
      cell(tr, percent(row.measures.relative_variance));
      cell(tr, percent(row.measures.variance_explained));
      cell(tr, row.measures.mean_marker_error_mm.toFixed(3));
      cell(tr, row.pca ? percent(row.pca.variance_explained) : "");
      cell(tr, row.pca ? row.pca.mean_marker_error_mm.toFixed(3) : "");
      body.appendChild(tr);
    }
  }

  function renderControls() {
    element("step-title").textContent = "Step " + (steps.length + 1) + ": component " + (steps.length + 1) +
      " of the residual (" + percent(1 - residual.remaining / total) + " of the variance explained so far; degree " +
      degree + ", " + DEGREE_NAMES[degree] + ")" + (replaying !== null ? "; replaying " + replaying : "");
    const chips = element("selected");
    chips.textContent = "";
    for (const name of guide.markers) {
      const chip = document.createElement("button");
      chip.type = "button";
      chip.className = "chip";
      chip.textContent = name + " \u00d7";
      chip.title = "remove " + name + " from the guide";
      chip.addEventListener("click", function () { toggleMarker(name); });
      chips.appendChild(chip);
    }
    if (!guide.markers.length) chips.textContent = "No marker selected.";
    for (const box of axisBoxes) box.checked = guide.axes.indexOf(box.value) >= 0;
    if (nameInput.value !== guide.name) nameInput.value = guide.name;
    degreeSelect.value = String(degree);
    element("accept").disabled = !candidate;
    element("undo").disabled = !steps.length;
    element("pause").textContent = paused ? "Play" : "Pause";
    const status = element("status");
    status.textContent = message.text;
    status.className = message.error ? "" : "ok";
  }

  // After a change: refit (when the residual or the guide changed), redraw, rewrite the text.
  function update(changed) {
    if (changed) {
      neutralCache = null;
      refit();
    }
    element("measures-plain").textContent = measuresText(plain, "plain");
    element("measures-guided").textContent = measuresText(candidate, "guided");
    renderControls();
    renderTable();
    draw();
  }

  // ---------------------------------------------------------------- exports
  // A YAML double-quoted scalar: printable ASCII as is, everything else escaped.
  function yamlString(text) {
    let out = '"';
    for (const character of String(text)) {
      const code = character.codePointAt(0);
      if (character === '"') out += '\\"';
      else if (character === "\\") out += "\\\\";
      else if (code >= 0x20 && code < 0x7f) out += character;
      else if (code <= 0xffff) out += "\\u" + code.toString(16).padStart(4, "0");
      else out += "\\U" + code.toString(16).padStart(8, "0");
    }
    return out + '"';
  }

  function guideSetName() {
    const name = setName.value.trim();
    return /^[A-Za-z0-9_-]+$/.test(name) ? name : null;
  }

  function exportYaml() {
    const name = guideSetName();
    if (name === null) {
      say("The guide set name must be letters, digits, '-' or '_' (a config's guide set names are), got " + JSON.stringify(setName.value) + ".", true);
      update(false);
      return null;
    }
    if (!steps.length) {
      say("Accept at least one component before exporting the guide set.", true);
      update(false);
      return null;
    }
    const model = name + "-" + (DEGREE_NAMES[degree] === "linear" || DEGREE_NAMES[degree] === "cubic" ? DEGREE_NAMES[degree] : "degree" + degree);
    const lines = [
      "  # Designed step by step in the guide designer on " + nFrames + " frames of " + nMarkers + " markers.",
      '  # Paste below "guide_sets:" in the config.',
      "  " + name + ":",
    ];
    for (const step of steps) {
      lines.push("    - name: " + yamlString(step.guide.name));
      lines.push("      markers: [" + step.guide.markers.map(yamlString).join(", ") + "]");
      if (step.guide.axes !== LETTERS) lines.push("      axes: " + yamlString(step.guide.axes));
    }
    lines.push('  # And below "models:", the model of this design (one degree for all its components):');
    lines.push("  #   " + model + ": {degree: " + degree + ", guide_set: " + name + "}");
    say("Guide set " + name + " exported: " + steps.length + " components.", false);
    update(false);
    return lines.join("\n") + "\n";
  }

  function sessionRecord() {
    return {
      format: "gnome-designer-session",
      version: 1,
      n_frames: nFrames,
      n_dims: nDims,
      markers: markers.slice(),
      degree: degree,
      guide_set: guideSetName(),
      replayed_from: replaying,
      total_variance: total / nFrames,
      steps: steps.map(function (step, k) {
        return {
          step: k + 1,
          plain: step.plain ? Object.assign(measures(step.plain), { moves_most: movers(step.plain, 5) }) : null,
          guide: { name: step.guide.name, markers: step.guide.markers.slice(), axes: step.guide.axes },
          explained: measures(step.component),
          plain_pca: pcaMeasures(k + 1),
        };
      }),
    };
  }

  function exportSession() {
    const text = JSON.stringify(sessionRecord(), null, 2) + "\n";
    say("Session record exported: " + steps.length + " steps.", false);
    update(false);
    return text;
  }

  // ---------------------------------------------------------------- for tests and scripting
  function summary(component) {
    if (!component) return null;
    return Object.assign({
      columns: component.columns.slice(),
      degree: component.degree,
      direction: Array.from(component.direction),
      score_mean: component.scoreMean,
      score_std: component.scoreStd,
      score_min: component.scoreMin,
      score_max: component.scoreMax,
      coefficients: component.coefficients.map(function (row) { return Array.from(row); }),
      milliseconds: component.milliseconds,
    }, measures(component));
  }

  window.gnomeDesigner = {
    state: function () {
      return {
        limited: false,
        step: steps.length,
        degree: degree,
        guide: copyGuide(guide),
        columns: guide.markers.length ? guideColumns(guide) : [],
        plain: summary(plain),
        candidate: summary(candidate),
        accepted: steps.map(function (s) { return Object.assign(summary(s.component), { guide: copyGuide(s.guide) }); }),
        queue: queue.map(function (g) { return g.name; }),
        replaying: replaying,
        message: message.text,
        error: message.error,
        phase: phase,
        paused: paused,
        drawn: { plain: drawn.plain, guided: drawn.guided },
        table: tableRows().map(function (row) {
          return { k: row.k, name: row.guide.name, candidate: row.candidate, measures: row.measures, pca: row.pca };
        }),
      };
    },
    scores: function (k) { return Array.from(steps[k].component.scores); },
    candidateScores: function () { return candidate ? Array.from(candidate.scores) : null; },
    decode: function (kind, score) { return decodeAt(kind === "plain" ? plain : candidate, score); },
    // Where each marker's hollow circle is, per canvas, in CSS pixels from the canvas's content box.
    layout: function () {
      const neutral = positionsOf(neutralFlat());
      return [].concat(panels.plain, panels.guided).map(function (panel) {
        return {
          id: panel.id,
          border: panel.canvas.clientLeft,
          points: neutral.map(function (point) { return toPixel(panel, point); }),
        };
      });
    },
    pause: function () { paused = true; update(false); },
    setPhase: function (at) { paused = true; phase = Math.min(Math.max(Number(at), 0), 1); update(false); },
    exportYaml: exportYaml,
    exportSession: exportSession,
    session: sessionRecord,
  };
  update(true);
  requestAnimationFrame(tick);
