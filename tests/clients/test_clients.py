"""The MATLAB/Octave and R reference clients (clients/) against gnome.Model.

The test vector is made here: small models fitted on simulated faces (guided and plain, 2-D and
3-D, degree 1 to 5), frames inside and beyond the training score range plus one frame with a
missing value, and Python's scores and reconstructions.  Octave and Rscript each run once over all
of it, and must reproduce the scores and the reconstructions within 1e-9 (mm, score units).
"""

import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from gnome import Model
from gnome.synth import ARTICULATORS, MARKERS, articulate

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from samples import unavailable  # noqa: E402

pytestmark = pytest.mark.clients

REPO = Path(__file__).resolve().parents[2]
CLIENTS = REPO / "clients"
TOLERANCE = 1e-9
# Decoding is checked with every component and with the first TRUNCATED only.
TRUNCATED = 2

# Centre and half range of each articulator in the training frames (deg, mm, -1..1).
ARTICULATOR_RANGE = {
    "jaw_open": (8.0, 7.0),
    "jaw_protrusion": (0.0, 2.0),
    "jaw_shift": (0.0, 1.0),
    "lip_round": (0.0, 0.8),
    "lip_aperture": (2.0, 3.0),
    "lip_raise": (0.0, 2.0),
    "tongue_root": (0.0, 3.0),
}
FACE_3D = ["NSR", "ULC", "ULR", "LLC", "LLL", "RMC", "LMC", "CHN", "RCHN", "LCHN", "SUB1", "SUB2"]
MIDLINE_2D = ["NSR", "NTIP", "ULC", "LLC", "CHN", "SUB1", "SUB2"]
# name: (n_dims, markers, degree, guides as (component, markers, axis indices or None) or a plain count)
CASES = {
    "guided_cubic_3d": (
        3,
        FACE_3D,
        3,
        [
            ("jaw", ["CHN", "RCHN", "LCHN"], (1, 2)),
            ("lips", ["ULC", "ULR", "LLC", "LLL", "RMC", "LMC"], None),
            ("tongue", ["SUB1", "SUB2"], (2,)),
            ("rest", FACE_3D, None),
        ],
    ),
    "plain_linear_2d": (2, MIDLINE_2D, 1, 3),
    "guided_quintic_2d": (
        2,
        MIDLINE_2D,
        5,
        [("jaw", ["CHN"], (1,)), ("lips", ["ULC", "LLC"], None), ("tongue", ["SUB1", "SUB2"], (1,))],
    ),
    "plain_quartic_3d": (3, FACE_3D, 4, 3),
    "guided_quadratic_3d": (3, FACE_3D, 2, [("jaw", ["CHN", "SUB1"], None), ("lips", ["ULC", "LLC"], (2,))]),
}
ERROR_CASES = "errors"
# What each client must say, in the order the drivers below try the bad calls.
ERRORS = [
    r"absent\.json: no such model file",
    r"not_json\.json: not valid JSON",
    r"wrong_format\.json: not a gnome-model file \(key 'format' is missing or different\)",
    r"version_2\.json: format version 2 is not supported \(these clients read version 1\)",
    r"short_coefficients\.json: component 1 \('jaw'\): coefficients have shape 3 x 36, expected 4 x 36",
    r"column_out_of_range\.json: component 1 \('jaw'\): guide_columns must be integers from 0 to 35 "
    r"\(0-based\), got 36",
    r"gnome_encode: X has 5 columns, the model has 36 \(12 markers x 3 dimensions\)",
    r"gnome_decode: scores has 9 columns, the model has 4 components",
]

OCTAVE_DRIVER = r"""
addpath(getenv('GNOME_CLIENT_DIR'));
put = @(path, values) dlmwrite(path, values, 'precision', '%.17g');
cases = strsplit(getenv('GNOME_CASES'), pathsep);
for i = 1:numel(cases)
  folder = cases{i};
  model = gnome_load(fullfile(folder, 'model.json'));
  frames = dlmread(fullfile(folder, 'frames.csv'), ',', 1, 0);
  scores = dlmread(fullfile(folder, 'expected_scores.csv'), ',', 1, 0);
  truncated = str2double(getenv('GNOME_TRUNCATED'));
  put(fullfile(folder, 'octave_scores.csv'), gnome_encode(model, frames));
  put(fullfile(folder, 'octave_decoded.csv'), gnome_decode(model, scores));
  put(fullfile(folder, 'octave_decoded_truncated.csv'), gnome_decode(model, scores(:, 1:truncated)));
end
folder = getenv('GNOME_ERRORS');
model = gnome_load(fullfile(cases{1}, 'model.json'));
attempts = {
  @() gnome_load(fullfile(folder, 'absent.json')), ...
  @() gnome_load(fullfile(folder, 'not_json.json')), ...
  @() gnome_load(fullfile(folder, 'wrong_format.json')), ...
  @() gnome_load(fullfile(folder, 'version_2.json')), ...
  @() gnome_load(fullfile(folder, 'short_coefficients.json')), ...
  @() gnome_load(fullfile(folder, 'column_out_of_range.json')), ...
  @() gnome_encode(model, zeros(2, 5)), ...
  @() gnome_decode(model, zeros(2, 9))};
out = fopen(fullfile(folder, 'octave_errors.txt'), 'w');
for j = 1:numel(attempts)
  try
    attempts{j}();
    message = 'no error';
  catch failure
    message = failure.message;
  end
  fprintf(out, '%s\n', regexprep(message, '\s+', ' '));
end
fclose(out);
"""

R_DRIVER = r"""
source(file.path(Sys.getenv("GNOME_CLIENT_DIR"), "gnome.R"))
put <- function(path, values) {
  writeLines(apply(values, 1, function(row) paste(sprintf("%.17g", row), collapse = ",")), path)
}
cases <- strsplit(Sys.getenv("GNOME_CASES"), .Platform$path.sep)[[1]]
truncated <- as.integer(Sys.getenv("GNOME_TRUNCATED"))
for (folder in cases) {
  model <- gnome_load(file.path(folder, "model.json"))
  frames <- as.matrix(read.csv(file.path(folder, "frames.csv"), check.names = FALSE))
  scores <- as.matrix(read.csv(file.path(folder, "expected_scores.csv"), check.names = FALSE))
  put(file.path(folder, "R_scores.csv"), gnome_encode(model, frames))
  put(file.path(folder, "R_decoded.csv"), gnome_decode(model, scores))
  put(file.path(folder, "R_decoded_truncated.csv"), gnome_decode(model, scores[, 1:truncated, drop = FALSE]))
}
folder <- Sys.getenv("GNOME_ERRORS")
model <- gnome_load(file.path(cases[1], "model.json"))
attempts <- list(
  function() gnome_load(file.path(folder, "absent.json")),
  function() gnome_load(file.path(folder, "not_json.json")),
  function() gnome_load(file.path(folder, "wrong_format.json")),
  function() gnome_load(file.path(folder, "version_2.json")),
  function() gnome_load(file.path(folder, "short_coefficients.json")),
  function() gnome_load(file.path(folder, "column_out_of_range.json")),
  function() gnome_encode(model, matrix(0, 2, 5)),
  function() gnome_decode(model, matrix(0, 2, 9))
)
messages <- vapply(attempts, function(attempt) {
  tryCatch({ attempt(); "no error" }, error = function(e) gsub("\\s+", " ", conditionMessage(e)))
}, "")
writeLines(messages, file.path(folder, "R_errors.txt"))
"""


def smooth_articulators(rng, n_frames, *, spread=1.0):
    """Articulator trajectories, sums of slow sinusoids; ``spread`` > 1 goes beyond the training range."""
    time = np.linspace(0.0, 1.0, n_frames)[:, None]
    wave = np.zeros((n_frames, len(ARTICULATORS)))
    for _ in range(3):
        frequency = rng.uniform(0.5, 4.0, len(ARTICULATORS))
        phase = rng.uniform(0.0, 2 * np.pi, len(ARTICULATORS))
        wave += rng.uniform(0.3, 1.0, len(ARTICULATORS)) * np.sin(2 * np.pi * frequency * time + phase)
    wave /= np.abs(wave).max(axis=0)
    centre, half = np.array([ARTICULATOR_RANGE[name] for name in ARTICULATORS]).T
    return centre + spread * half * wave


def frames_of(articulators, markers, n_dims, rng):
    """Rows of marker_index * n_dims + axis; 2-D data keep the anterior and vertical axes."""
    coords = articulate(articulators)[:, [MARKERS.index(m) for m in markers], 3 - n_dims :]
    coords = coords + rng.normal(0.0, 0.05, coords.shape)
    return coords.reshape(len(coords), -1)


def write_csv(path, header, values):
    """Every value at full precision (shortest round trip); NaN as R and Octave read it."""
    lines = [",".join(header)]
    lines += [",".join("NaN" if np.isnan(v) else repr(float(v)) for v in row) for row in values]
    path.write_text("\n".join(lines) + "\n")


def column_names(markers, n_dims):
    axes = "xyz" if n_dims == 3 else "yz"
    return [f"{marker}_{axis}" for marker in markers for axis in axes]


def make_case(folder, n_dims, markers, degree, guides, rng):
    training = frames_of(smooth_articulators(rng, 300), markers, n_dims, rng)
    if isinstance(guides, int):
        model = Model(guides, degree=degree).fit(training)
    else:
        columns = [
            [markers.index(m) * n_dims + axis for m in names for axis in (axes or range(n_dims))]
            for _, names, axes in guides
        ]
        model = Model(len(guides), degree=degree, guides=columns, component_names=[g[0] for g in guides])
        model.fit(training)
    model.save(folder / "model.json", markers=markers, n_dims=n_dims, extra={"alignment": None})
    beyond = frames_of(smooth_articulators(rng, 60, spread=1.8), markers, n_dims, rng)
    # A frame with one missing value: every score of it is NaN.
    missing = training[:1].copy()
    missing[0, -1] = np.nan
    frames = np.vstack([training[::10], beyond, missing])
    finite = np.isfinite(frames).all(axis=1)
    scores = np.full((len(frames), len(model.directions_)), np.nan)
    scores[finite] = model.transform(frames[finite])
    decoded = np.full(frames.shape, np.nan)
    decoded[finite] = model.inverse_transform(scores[finite])
    truncated = np.full(frames.shape, np.nan)
    truncated[finite] = model.inverse_transform(scores[finite, :TRUNCATED])
    write_csv(folder / "frames.csv", column_names(markers, n_dims), frames)
    write_csv(folder / "expected_scores.csv", model.component_names_, scores)
    write_csv(folder / "expected_decoded.csv", column_names(markers, n_dims), decoded)
    write_csv(folder / "expected_decoded_truncated.csv", column_names(markers, n_dims), truncated)
    return {"model": model, "frames": frames, "scores": scores, "decoded": decoded, "decoded_truncated": truncated}


def make_bad_files(folder, model_path):
    folder.mkdir()
    document = json.loads(model_path.read_text())
    (folder / "not_json.json").write_text("{ not json")

    def variant(name, change):
        changed = json.loads(json.dumps(document))
        change(changed)
        (folder / name).write_text(json.dumps(changed))

    variant("wrong_format.json", lambda d: d.update(format="something-else"))
    variant("version_2.json", lambda d: d.update(version=2))
    variant("short_coefficients.json", lambda d: d["components"][0]["coefficients"].pop())
    variant("column_out_of_range.json", lambda d: d["components"][0]["guide_columns"].__setitem__(0, len(d["mean"])))


@pytest.fixture(scope="module")
def test_vector(tmp_path_factory):
    root = tmp_path_factory.mktemp("client_vector")
    rng = np.random.default_rng(19)
    cases = {}
    for name, (n_dims, markers, degree, guides) in CASES.items():
        (root / name).mkdir()
        cases[name] = make_case(root / name, n_dims, markers, degree, guides, rng)
    make_bad_files(root / ERROR_CASES, root / next(iter(CASES)) / "model.json")
    return root, cases


def run_client(client, root):
    env = dict(
        os.environ,
        GNOME_CASES=os.pathsep.join(str(root / name) for name in CASES),
        GNOME_ERRORS=str(root / ERROR_CASES),
        GNOME_TRUNCATED=str(TRUNCATED),
    )
    if client == "octave":
        if shutil.which("octave") is None:
            unavailable("the Octave client test needs octave (Debian package octave)")
        env["GNOME_CLIENT_DIR"] = str(CLIENTS / "matlab")
        # --no-history: Octave 7 otherwise complains on exit where it cannot write its history.
        command = ["octave", "--no-gui", "--quiet", "--no-history", "--eval", OCTAVE_DRIVER]
    else:
        if shutil.which("Rscript") is None:
            unavailable("the R client test needs Rscript (Debian package r-base-core)")
        probe = subprocess.run(["Rscript", "-e", "library(jsonlite)"], capture_output=True, text=True)
        if probe.returncode != 0:
            unavailable("the R client test needs the R package jsonlite (Debian package r-cran-jsonlite)")
        env["GNOME_CLIENT_DIR"] = str(CLIENTS / "R")
        command = ["Rscript", "-e", R_DRIVER]
    done = subprocess.run(command, env=env, capture_output=True, text=True, timeout=300, cwd=root)
    assert done.returncode == 0, f"{client} failed ({done.returncode}):\n{done.stdout}\n{done.stderr}"


@pytest.fixture(scope="module", params=["octave", "R"])
def client(request, test_vector):
    root, _ = test_vector
    run_client(request.param, root)
    return request.param


def read_output(path):
    return np.loadtxt(path, delimiter=",", ndmin=2)


def assert_close(path, expected):
    got = read_output(path)
    assert got.shape == expected.shape, f"{path.name}: shape {got.shape}, expected {expected.shape}"
    assert np.array_equal(np.isnan(got), np.isnan(expected)), f"{path.name}: NaN in other places than Python's"
    finite = np.isfinite(expected)
    error = np.abs(got[finite] - expected[finite]).max()
    assert error <= TOLERANCE, f"{path.name}: differs from Python by up to {error:.3g} (tolerance {TOLERANCE:g})"


@pytest.mark.parametrize("case", list(CASES))
def test_client_scores_match_python(client, test_vector, case):
    root, cases = test_vector
    assert_close(root / case / f"{client}_scores.csv", cases[case]["scores"])


@pytest.mark.parametrize("case", list(CASES))
def test_client_reconstructions_match_python(client, test_vector, case):
    root, cases = test_vector
    assert_close(root / case / f"{client}_decoded.csv", cases[case]["decoded"])
    assert_close(root / case / f"{client}_decoded_truncated.csv", cases[case]["decoded_truncated"])


def test_client_frame_with_missing_value_gets_nan(client, test_vector):
    root, cases = test_vector
    for case in CASES:
        scores = read_output(root / case / f"{client}_scores.csv")
        assert np.isnan(scores[-1]).all() and np.isfinite(scores[:-1]).all(), case


def test_client_errors_name_the_file_and_the_problem(client, test_vector):
    root, _ = test_vector
    messages = (root / ERROR_CASES / f"{client}_errors.txt").read_text().splitlines()
    assert len(messages) == len(ERRORS), messages
    for pattern, message in zip(ERRORS, messages):
        assert re.search(pattern, message), f"{client}: expected /{pattern}/, got {message!r}"


def test_vector_reaches_beyond_the_training_range(test_vector):
    """The frames leave every component's range on both sides, where the held powers matter."""
    _, cases = test_vector
    for name, case in cases.items():
        model, scores = case["model"], case["scores"][:-1]
        assert (scores < model.score_min_).any(axis=0).all(), name
        assert (scores > model.score_max_).any(axis=0).all(), name
        if model.degree_ == 1:
            continue
        # Unheld powers would move the reconstruction far more than the tolerance.
        z = (scores - model.score_mean_) / model.score_std_
        unheld = model.mean_ + sum(
            np.vander(z[:, k], model.degree_ + 1, increasing=True) @ model.coefficients_[k] for k in range(z.shape[1])
        )
        assert np.abs(unheld - case["decoded"][:-1]).max() > 1e3 * TOLERANCE, name
