"""The model file: every file the workflow writes loads, and every other file is one ModelFileError.

The published JSON Schema (workflow/schemas/model.schema.json) and the loader's own checks are
compared on valid files, on each crafted file below and on files mutated by hypothesis.
"""

import ast
import copy
import json
import os
import re
from pathlib import Path

import jsonschema
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis_profiles import examples

from gnome import Model
from gnome import model_file
from gnome.frames import Frames
from gnome.io import write_c3d
from gnome.model_file import MAX_CONTAINERS, ModelFileError
from gnome.recording import Recording
from gnome.specs import alignment_from_frames, fit_study_model, save_study_model

REPO = Path(__file__).resolve().parents[2]
SCHEMA = json.loads((REPO / "workflow" / "schemas" / "model.schema.json").read_text())
VALIDATOR = jsonschema.Draft202012Validator(SCHEMA)
# GNOME_FUZZ_EXAMPLES=5000 runs the mutation test at length; otherwise the hypothesis profile
# decides (tests/hypothesis_profiles.py).
FUZZ_EXAMPLES = int(os.environ.get("GNOME_FUZZ_EXAMPLES", examples(100)))

MARKERS = ["CHN", "LLIP", "ULIP", "LMC", "RMC"]
REFERENCE_MARKERS = ["RTMP", "LTMP", "FHC"]
GUIDE_SETS = {
    3: [
        {"name": "jaw", "markers": ["CHN"]},
        {"name": "lips", "markers": ["LLIP", "ULIP"], "axes": "yz"},
        {"name": "corners", "markers": ["RMC", "LMC"], "axes": "x"},
    ],
    2: [
        {"name": "jaw", "markers": ["CHN"]},
        {"name": "lips", "markers": ["LLIP", "ULIP"], "axes": "z"},
        {"name": "corners", "markers": ["LMC", "RMC"], "axes": "y"},
    ],
}


def make_coords(n_dims, n_frames=160, seed=0):
    """Made-up frames, shape (n_frames, 5, n_dims): three latent movements, one of them bent."""
    rng = np.random.default_rng(seed)
    n_vars = len(MARKERS) * n_dims
    latent = rng.normal(size=(n_frames, 3))
    flat = latent @ rng.normal(size=(3, n_vars)) + 0.3 * latent[:, :1] ** 2 @ rng.normal(size=(1, n_vars))
    flat += 0.05 * rng.normal(size=(n_frames, n_vars))
    neutral = rng.normal(scale=20.0, size=(len(MARKERS), n_dims))
    return neutral + flat.reshape(n_frames, len(MARKERS), n_dims)


def make_frames(n_dims, method="weighted"):
    """An aligned frames file as the workflow's align_heads writes it (the keys save_study_model reads)."""
    reference = np.array([[70.0, 0.0, 0.0], [-70.0, 0.0, 0.0], [0.0, 90.0, 40.0]])[:, :n_dims]
    coords = make_coords(n_dims)
    n_frames = coords.shape[0]
    return Frames(
        coords=coords,
        markers=MARKERS,
        utterance=["u"] * n_frames,
        frame=np.arange(n_frames),
        alignment_method=method,
        reference_markers=REFERENCE_MARKERS,
        reference_shape=reference,
        reference_weights=np.array([1.0, 1.0, 0.5]),
        reference_residual_mm=np.zeros(n_frames),
    )


def fit_and_save(path, *, guided, degree, n_dims, method="weighted"):
    frames = make_frames(n_dims, method)
    model, axes = fit_study_model(
        frames.coords,
        MARKERS,
        degree=degree,
        n_components=3,
        guide_set=GUIDE_SETS[n_dims] if guided else None,
        guide_set_name="guide set 'paper'",
    )
    save_study_model(
        model,
        path,
        frames=frames,
        guide_axes=axes,
        name=f"{'guided' if guided else 'plain'}-{degree}",
        guide_set_name="paper" if guided else None,
        max_gap=10,
    )
    return model, frames, axes


@pytest.fixture(scope="module")
def valid(tmp_path_factory):
    """The text of a guided cubic 3-D model file (weighted alignment) and its path."""
    path = tmp_path_factory.mktemp("valid") / "model.json"
    fit_and_save(path, guided=True, degree=3, n_dims=3)
    return path.read_text()


def write(tmp_path, document=None, *, text=None, data=None):
    """A model file of ``document`` (or raw ``text`` or bytes ``data``) in tmp_path."""
    path = tmp_path / "model.json"
    if data is None:
        data = (json.dumps(document) if text is None else text).encode("utf-8")
    path.write_bytes(data)
    return path


def schema_errors(document):
    return [error.message for error in VALIDATOR.iter_errors(document)]


# ---------------------------------------------------------------------- files the workflow writes


@pytest.mark.parametrize("n_dims", [2, 3])
@pytest.mark.parametrize("degree", [1, 3])
@pytest.mark.parametrize("guided", [False, True])
def test_every_model_the_workflow_writes_loads_and_equals_the_fitted_one(tmp_path, guided, degree, n_dims):
    path = tmp_path / "model.json"
    model, frames, axes = fit_and_save(path, guided=guided, degree=degree, n_dims=n_dims)
    document = json.loads(path.read_text())
    assert schema_errors(document) == []
    loaded = Model.load(path)
    new = make_coords(n_dims, n_frames=40, seed=1).reshape(40, -1)
    np.testing.assert_array_equal(loaded.transform(new), model.transform(new))
    scores = model.transform(new)
    np.testing.assert_array_equal(loaded.inverse_transform(scores), model.inverse_transform(scores))
    for name in ("mean_", "score_mean_", "score_std_", "score_min_", "score_max_", "variance_explained_"):
        np.testing.assert_array_equal(getattr(loaded, name), getattr(model, name))
    for ours, theirs in zip(loaded.guide_columns_, model.guide_columns_):
        np.testing.assert_array_equal(ours, theirs)
    assert loaded.component_names_ == model.component_names_
    assert (loaded.degree_, loaded.n_frames_, loaded.total_variance_) == (degree, 160, model.total_variance_)
    assert (loaded.markers_, loaded.n_dims_, loaded.max_gap_frames_) == (MARKERS, n_dims, 10)
    assert loaded.alignment_ == alignment_from_frames(frames)
    assert loaded.alignment_["weights"] == {"RTMP": 1.0, "LTMP": 1.0, "FHC": 0.5}
    # The loaded model writes the same file again.
    again = tmp_path / "again.json"
    extra = {key: document[key] for key in ("model", "guide_set", "alignment", "max_gap_frames")}
    loaded.save(again, markers=loaded.markers_, n_dims=loaded.n_dims_, guide_axes=axes, extra=extra)
    assert again.read_bytes() == path.read_bytes()


def test_models_saved_without_markers_or_alignment_as_the_cli_writes_them_load(tmp_path):
    coords = make_coords(3)
    X = coords.reshape(len(coords), -1)
    model = Model(2, degree=3).fit(X)
    bare = tmp_path / "bare.json"
    model.save(bare)
    cli = tmp_path / "cli.json"
    alignment = {"method": "kabsch", "reference_markers": REFERENCE_MARKERS, "reference": np.eye(3).tolist()}
    model.save(cli, markers=MARKERS, n_dims=3, extra={"guide_set": None, "alignment": alignment, "max_gap_frames": 10})
    for path in (bare, cli):
        assert schema_errors(json.loads(path.read_text())) == []
        np.testing.assert_array_equal(Model.load(path).transform(X), model.transform(X))
    assert Model.load(bare).markers_ is None
    assert Model.load(cli).alignment_ == alignment


def test_save_refuses_to_write_a_file_that_would_not_load(tmp_path):
    model = Model(2).fit(make_coords(3).reshape(160, -1))
    path = tmp_path / "model.json"
    with pytest.raises(ModelFileError, match=r"model\.json: max_gap_frames: must be >= 0, got -1"):
        model.save(path, markers=MARKERS, extra={"max_gap_frames": -1})
    with pytest.raises(ModelFileError, match=r"model\.json: markers\[1\]: 'CHN' repeats markers\[0\]"):
        model.save(path, markers=["CHN", "CHN", "A", "B", "C"])
    with pytest.raises(ModelFileError, match=r"model\.json: mean: has 15 values, not a whole number of 2-D markers"):
        model.save(path, n_dims=2)
    assert not path.exists()


# ---------------------------------------------------------------------- the cases, one each


def test_deeply_nested_json_is_a_model_file_error_not_a_recursion_error(tmp_path, valid):
    # Deeper than Python's recursion limit, fewer brackets than MAX_CONTAINERS.
    text = valid.replace('"mean": [', '"mean": [' + "[" * 5000 + "]" * 5000 + ",", 1)
    with pytest.raises(ModelFileError, match=r"model\.json: nests arrays or objects too deeply to be read"):
        Model.load(write(tmp_path, text=text))


def test_1e400_is_refused_naming_the_field_not_an_overflow_error(tmp_path, valid):
    document = json.loads(valid)
    text = json.dumps(document).replace(f'"n_frames": {document["n_frames"]}', '"n_frames": 1e400')
    with pytest.raises(
        ModelFileError,
        match=r"model\.json: n_frames: must be an integer, got a number beyond the range of a 64-bit float",
    ):
        Model.load(write(tmp_path, text=text))
    document["components"][1]["score_std"] = 10**400  # a 401-digit integer literal
    with pytest.raises(
        ModelFileError, match=r"components\[1\]\.score_std: must be a finite number, got a number beyond"
    ):
        Model.load(write(tmp_path, document))


def test_non_utf8_bytes_are_refused_with_their_offset(tmp_path, valid):
    data = valid.encode("utf-8").replace(b'"jaw"', b'"ja\xff"')
    offset = data.index(b"\xff")
    with pytest.raises(ModelFileError, match=rf"model\.json: is not UTF-8 text \(byte 0xff at offset {offset}"):
        Model.load(write(tmp_path, data=data))


def test_nan_in_mean_is_refused_naming_the_value(tmp_path, valid):
    document = json.loads(valid)
    document["mean"][3] = float("nan")
    with pytest.raises(
        ModelFileError, match=r"model\.json: mean\[3\]: must be a finite number, got NaN \(not a JSON number\)"
    ):
        Model.load(write(tmp_path, document))


@pytest.mark.parametrize("n_dims", [0, 10**12])
def test_n_dims_other_than_2_or_3_is_refused(tmp_path, valid, n_dims):
    document = json.loads(valid)
    document["n_dims"] = n_dims
    with pytest.raises(ModelFileError, match=rf"model\.json: n_dims: must be 2 or 3, got {n_dims}$"):
        Model.load(write(tmp_path, document))


def test_markers_shorter_than_the_columns_are_refused(tmp_path, valid):
    document = json.loads(valid)
    document["markers"] = MARKERS[:-1]
    with pytest.raises(
        ModelFileError, match=r"model\.json: markers: 4 markers x 3 dimensions make 12 columns, but mean has 15 values"
    ):
        Model.load(write(tmp_path, document))


def test_negative_max_gap_frames_is_refused(tmp_path, valid):
    document = json.loads(valid)
    document["max_gap_frames"] = -1
    with pytest.raises(ModelFileError, match=r"model\.json: max_gap_frames: must be >= 0, got -1$"):
        Model.load(write(tmp_path, document))


def test_score_std_0_is_refused_and_never_reaches_encode(tmp_path, valid, capsys):
    from gnome.cli import main

    recording = tmp_path / "take.c3d"
    write_c3d(recording, Recording(make_coords(3, n_frames=20, seed=2), MARKERS, 100.0))
    document = json.loads(valid)
    document["alignment"] = None
    good = tmp_path / "good.json"
    good.write_text(json.dumps(document))
    assert main(["encode", str(good), str(recording), "-o", str(tmp_path / "good.csv")]) == 0
    document["components"][2]["score_std"] = 0
    path = write(tmp_path, document)
    with pytest.raises(ModelFileError, match=r"model\.json: components\[2\]\.score_std: must be > 0, got 0$"):
        Model.load(path)
    output = tmp_path / "parameters.csv"
    assert main(["encode", str(path), str(recording), "-o", str(output)]) == 1
    assert "components[2].score_std: must be > 0, got 0" in capsys.readouterr().err
    assert not output.exists()


# ---------------------------------------------------------------------- reading


def test_the_size_limit_is_checked_before_reading(tmp_path, monkeypatch):
    path = tmp_path / "model.json"
    with open(path, "wb") as stream:
        stream.truncate(model_file.MAX_FILE_BYTES + 1)  # sparse: nothing is written
    opened = []
    monkeypatch.setattr(model_file, "open", lambda *a, **k: opened.append(a), raising=False)
    with pytest.raises(
        ModelFileError, match=r"model\.json: is 16\.0 MiB \(16777217 bytes\), larger than the limit of 16\.0 MiB"
    ):
        Model.load(path)
    assert opened == []
    monkeypatch.undo()
    path.write_text("{}" + " " * 100)
    with pytest.raises(
        ModelFileError,
        match=r"model\.json: is 102 bytes, larger than the limit of 50 bytes for a model file \(Model\.load\(path, max_bytes=\.\.\.\) reads larger files\)",
    ):
        Model.load(path, max_bytes=50)


def test_files_that_cannot_be_read_or_are_not_json(tmp_path):
    with pytest.raises(ModelFileError, match=r"absent\.json: no such model file"):
        Model.load(tmp_path / "absent.json")
    with pytest.raises(ModelFileError, match=r": is a directory, not a model file"):
        Model.load(tmp_path)
    cases = [
        (b"", r"model\.json: is empty"),
        (
            b"{not json",
            r"model\.json: is not valid JSON \(Expecting property name enclosed in double quotes at line 1, column 2\)",
        ),
        (b"\xef\xbb\xbf{}", r"model\.json: is not valid JSON \(Unexpected UTF-8 BOM"),
        (
            b"[" * (MAX_CONTAINERS + 1),
            rf"model\.json: has {MAX_CONTAINERS + 1} opening brackets, more than the {MAX_CONTAINERS}",
        ),
        (b"[1, 2]", r"model\.json: must be a JSON object \(a gnome-model file\), got an array of 2 items"),
        (b'{"format": "other"}', r"model\.json: format: not a gnome-model file \(format is the string 'other'\)"),
        (b'{"version": 1}', r"model\.json: format: is missing: not a gnome-model file"),
        (
            b'{"format": "gnome-model", "version": 2}',
            r"version: format version 2 is not supported \(this reads version 1\)",
        ),
        (b'{"format": "gnome-model", "version": true}', r"version: format version true is not supported"),
    ]
    for data, message in cases:
        with pytest.raises(ModelFileError, match=message):
            Model.load(write(tmp_path, data=data))


def test_a_key_given_twice_is_refused_naming_the_object(tmp_path, valid):
    text = valid.replace('"score_std": ', '"score_std": 1.0, "score_std": ', 1)
    with pytest.raises(ModelFileError, match=r"model\.json: components\[0\]: gives the key 'score_std' more than once"):
        Model.load(write(tmp_path, text=text))
    text = valid.replace('"n_dims": 3', '"n_dims": 3, "n_dims": 3', 1)
    with pytest.raises(ModelFileError, match=r"model\.json: gives the key 'n_dims' more than once"):
        Model.load(write(tmp_path, text=text))


def test_model_file_error_is_a_value_error_that_names_its_parts_and_survives_a_copy():
    error = ModelFileError("m.json", "components[2].score_std", "must be > 0, got 0")
    assert isinstance(error, ValueError)
    assert str(error) == "m.json: components[2].score_std: must be > 0, got 0"
    # deepcopy rebuilds it through __reduce_ex__, as passing it between processes does.
    copy_ = copy.deepcopy(error)
    assert (copy_.source, copy_.field, copy_.problem, copy_.kind, str(copy_)) == (
        "m.json",
        "components[2].score_std",
        "must be > 0, got 0",
        "schema",
        str(error),
    )


def test_model_file_imports_nothing_else_of_the_package():
    tree = ast.parse((REPO / "workflow" / "gnome" / "model_file.py").read_text())
    imported = [
        node.module if isinstance(node, ast.ImportFrom) else alias.name
        for node in ast.walk(tree)
        if isinstance(node, (ast.Import, ast.ImportFrom))
        for alias in node.names
    ]
    relative = [node for node in ast.walk(tree) if isinstance(node, ast.ImportFrom) and node.level]
    assert relative == [] and not any(name and name.startswith("gnome") for name in imported)


# ---------------------------------------------------------------------- every field, and the schema agrees

MUTATIONS = [
    # (change to the valid document, message, kind)
    (lambda d: d.pop("mean"), r"mean: is missing", "schema"),
    (
        lambda d: d.update(extra=1),
        r"extra: is not a key of a gnome-model file \(the keys are: format, version",
        "schema",
    ),
    (lambda d: d.update(n_frames=0), r"n_frames: must be >= 1, got 0", "schema"),
    (lambda d: d.update(n_frames=2.5), r"n_frames: must be an integer, got 2\.5", "schema"),
    (lambda d: d.update(n_frames="160"), r"n_frames: must be an integer, got the string '160'", "schema"),
    (lambda d: d.update(n_frames=2**53 + 1), r"n_frames: must be <= 9007199254740992, got 9007199254740993", "schema"),
    (lambda d: d.update(n_dims=True), r"n_dims: must be 2 or 3, got true", "schema"),
    (lambda d: d.update(markers=[]), r"markers: must not be empty", "schema"),
    (lambda d: d["markers"].__setitem__(2, 7), r"markers\[2\]: must be a string, got 7", "schema"),
    (lambda d: d["markers"].__setitem__(2, ""), r"markers\[2\]: must not be empty", "schema"),
    (
        lambda d: d["markers"].__setitem__(2, "UL\x00IP"),
        r"markers\[2\]: contains the control character U\+0000 at position 2",
        "schema",
    ),
    (lambda d: d["markers"].__setitem__(2, "\ud800"), r"markers\[2\]: contains an unpaired surrogate U\+D800", "json"),
    (lambda d: d.update(mean=[]), r"mean: must not be empty", "schema"),
    (lambda d: d["mean"].__setitem__(0, "1.5"), r"mean\[0\]: must be a number, got the string '1\.5'", "schema"),
    (lambda d: d["mean"].__setitem__(0, None), r"mean\[0\]: must be a number, got null", "schema"),
    (
        lambda d: d["mean"].__setitem__(4, float("inf")),
        r"mean\[4\]: must be a finite number, got Infinity \(not a JSON number\)",
        "json",
    ),
    (lambda d: d.update(total_variance=0.0), r"total_variance: must be > 0, got 0\.0", "schema"),
    (lambda d: d.update(components=[]), r"components: must not be empty", "schema"),
    (lambda d: d.update(components={}), r"components: must be an array of components, got an object", "schema"),
    (
        lambda d: d["components"].__setitem__(1, [1]),
        r"components\[1\]: must be an object, got an array of 1 item",
        "schema",
    ),
    (lambda d: d["components"][1].pop("direction"), r"components\[1\]\.direction: is missing", "schema"),
    (
        lambda d: d["components"][1].update({"a b": 1}),
        r"components\[1\]\['a b'\]: is not a key of a component",
        "schema",
    ),
    (
        lambda d: d["components"][1].update(guide_axes="xx"),
        r"components\[1\]\.guide_axes: must be null or letters x, y, z",
        "schema",
    ),
    (
        lambda d: d["components"][1].update(guide_columns=[]),
        r"components\[1\]\.guide_columns: must not be empty",
        "schema",
    ),
    (
        lambda d: d["components"][1]["guide_columns"].__setitem__(0, -4),
        r"components\[1\]\.guide_columns\[0\]: must be >= 0, got -4",
        "schema",
    ),
    (
        lambda d: d["components"][1]["guide_columns"].__setitem__(1, d["components"][1]["guide_columns"][0]),
        r"components\[1\]\.guide_columns\[1\]: \d+ repeats components\[1\]\.guide_columns\[0\]",
        "schema",
    ),
    (lambda d: d["components"][1].update(degree=6), r"components\[1\]\.degree: must be <= 5, got 6", "schema"),
    (lambda d: d["components"][1].update(score_std=-1), r"components\[1\]\.score_std: must be > 0, got -1", "schema"),
    (
        lambda d: d["components"][1].update(coefficients=[[1.0]]),
        r"components\[1\]\.coefficients: must have 2 to 6 rows",
        "schema",
    ),
    (
        lambda d: d["components"][1]["coefficients"][2].__setitem__(3, [1.0]),
        r"components\[1\]\.coefficients\[2\]\[3\]: must be a number, got an array",
        "schema",
    ),
    (lambda d: d.update(alignment=[]), r"alignment: must be an object, got an array of 0 items", "schema"),
    (
        lambda d: d["alignment"].update(method="none"),
        r"alignment\.method: must be one of kabsch, weighted, umeyama, affine, got the string 'none'",
        "schema",
    ),
    (
        lambda d: d["alignment"]["weights"].update(FHC=-0.5),
        r"alignment\.weights\.FHC: must be >= 0, got -0\.5",
        "schema",
    ),
    (
        lambda d: d["alignment"].update(weights={}),
        r"alignment\.weights: must not be empty \(null for equal weights\)",
        "schema",
    ),
    (
        lambda d: d["alignment"].update(reference=[]),
        r"alignment\.reference: must have at least 1 rows \(one per marker\), got 0",
        "schema",
    ),
    (lambda d: d.update(model=3), r"model: must be a string, got 3", "schema"),
    # Rules that relate fields: beyond what JSON Schema states.
    (
        lambda d: d.update(markers=None),
        r"components\[0\]\.guide_markers: must be null when the file's markers is null",
        "consistency",
    ),
    (
        lambda d: d.update(markers=None, mean=d["mean"][:-1]),
        r"mean: has 14 values, not a whole number of 3-D markers",
        "consistency",
    ),
    (
        lambda d: d["components"][1].update(degree=1),
        r"components\[1\]\.degree: is 1, but components\[0\]\.degree is 3",
        "consistency",
    ),
    (
        lambda d: d["components"][2].update(name="jaw"),
        r"components\[2\]\.name: 'jaw' repeats components\[0\]\.name",
        "consistency",
    ),
    (
        lambda d: d["components"][1].update(guide_columns=None),
        r"components\[1\]\.guide_columns: is null, but components\[0\]\.guide_columns is an array",
        "consistency",
    ),
    (
        lambda d: d["components"][1]["guide_columns"].__setitem__(0, 15),
        r"components\[1\]\.guide_columns\[0\]: 15 is out of range: the model has 15 columns \(0 to 14\)",
        "consistency",
    ),
    (
        lambda d: d["components"][1].update(guide_markers=["LLIP"]),
        r"components\[1\]\.guide_markers: \['LLIP'\] are not the markers of guide_columns \(\['LLIP', 'ULIP'\]\)",
        "consistency",
    ),
    (
        lambda d: d["components"][1].update(guide_markers=None),
        r"components\[1\]\.guide_markers: is null, but the file names its markers",
        "consistency",
    ),
    (
        lambda d: d["components"][1].update(guide_axes="zy"),
        r"components\[1\]\.guide_columns: \[4, 5, 7, 8\] are not the columns of guide_markers with guide_axes 'zy' \(\[5, 4, 8, 7\]\)",
        "consistency",
    ),
    (
        lambda d: d["components"][1]["direction"].pop(),
        r"components\[1\]\.direction: has 3 values, but guide_columns has 4",
        "consistency",
    ),
    (
        lambda d: d["components"][1].update(direction=[2 * v for v in d["components"][1]["direction"]]),
        r"components\[1\]\.direction: has length 2; a direction is a unit vector \(within 1e-06\)",
        "consistency",
    ),
    (
        lambda d: d["components"][1]["coefficients"].pop(),
        r"components\[1\]\.coefficients: has 3 rows, but degree 3 needs 4",
        "consistency",
    ),
    (
        lambda d: d["components"][1]["coefficients"][0].pop(),
        r"components\[1\]\.coefficients\[0\]: has 14 values, but the model has 15 columns",
        "consistency",
    ),
    (
        lambda d: d["components"][1].update(score_min=1e9),
        r"components\[1\]\.score_min: is 1000000000\.0, above score_max",
        "consistency",
    ),
    (
        lambda d: d["alignment"].update(method="affine"),
        r"alignment\.reference_markers: has 3 markers, but method 'affine' needs at least 4 in 3-D",
        "consistency",
    ),
    (
        lambda d: d["alignment"]["reference"].pop(),
        r"alignment\.reference: has 2 rows, but there are 3 reference markers",
        "consistency",
    ),
    (
        lambda d: d["alignment"]["reference"][0].pop(),
        r"alignment\.reference\[0\]: has 2 values, but n_dims is 3",
        "consistency",
    ),
    (
        lambda d: d["alignment"]["weights"].pop("FHC"),
        r"alignment\.weights: must give one weight per reference marker; missing: \['FHC'\]",
        "consistency",
    ),
    (
        lambda d: d["alignment"].update(weights={"RTMP": 0, "LTMP": 0, "FHC": 0}),
        r"alignment\.weights: are all 0",
        "consistency",
    ),
]


@pytest.mark.parametrize("change, message, kind", MUTATIONS)
def test_each_field_is_checked_and_the_schema_agrees(tmp_path, valid, change, message, kind):
    document = json.loads(valid)
    change(document)
    with pytest.raises(ModelFileError, match=rf"model\.json: {message}") as raised:
        Model.load(write(tmp_path, text=json.dumps(document)))
    assert raised.value.kind == kind
    if kind == "schema":
        assert schema_errors(document)
    elif kind == "consistency":
        assert schema_errors(document) == []


def test_the_published_schema_is_a_valid_json_schema_and_states_the_limits():
    jsonschema.Draft202012Validator.check_schema(SCHEMA)
    properties = SCHEMA["properties"]
    assert properties["n_dims"]["enum"] == [2, 3]
    assert properties["format"]["const"] == model_file.FORMAT_NAME
    assert properties["version"]["const"] == model_file.FORMAT_VERSION
    component = SCHEMA["$defs"]["component"]
    assert component["required"] == list(model_file.COMPONENT_KEYS)
    assert component["properties"]["degree"]["maximum"] == model_file.MAX_DEGREE
    assert sorted(SCHEMA["required"]) == sorted(model_file.TOP_REQUIRED)
    assert sorted(properties) == sorted((*model_file.TOP_REQUIRED, *model_file.TOP_OPTIONAL))
    assert component["properties"]["guide_axes"]["anyOf"][1]["enum"] == list(model_file.GUIDE_AXES)
    assert SCHEMA["$defs"]["alignment"]["properties"]["method"]["enum"] == list(model_file.ALIGNMENT_METHODS)


# ---------------------------------------------------------------------- mutations by hypothesis


def strict_json(data):
    """The document if ``data`` is UTF-8 JSON with no key twice and no NaN, else None (an oracle)."""

    def no_duplicates(pairs):
        if len({key for key, _ in pairs}) != len(pairs):
            raise ValueError("duplicate key")
        return dict(pairs)

    def no_constants(name):
        raise ValueError(name)

    try:
        return json.loads(data.decode("utf-8"), object_pairs_hook=no_duplicates, parse_constant=no_constants)
    except (UnicodeDecodeError, ValueError, RecursionError):
        return None


def has_unpaired_surrogate(value):
    if isinstance(value, str):
        return bool(re.search("[\ud800-\udfff]", value))
    if isinstance(value, list):
        return any(has_unpaired_surrogate(item) for item in value)
    if isinstance(value, dict):
        return any(has_unpaired_surrogate(key) or has_unpaired_surrogate(item) for key, item in value.items())
    return False


def as_floats(value):
    if isinstance(value, dict):
        return {key: as_floats(item) for key, item in value.items()}
    if isinstance(value, list):
        return [as_floats(item) for item in value]
    return float(value) if type(value) is int else value


def paths_of(value, prefix=()):
    """Every path (tuple of keys and indices) into a JSON value, the value itself first."""
    yield prefix
    items = value.items() if isinstance(value, dict) else enumerate(value) if isinstance(value, list) else ()
    for key, item in items:
        yield from paths_of(item, (*prefix, key))


def at(document, path):
    for key in path:
        document = document[key]
    return document


JSON_VALUES = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(min_value=-3, max_value=20),
    st.sampled_from([10**12, 2**53, 2**53 + 1, -(10**400), 10**400]),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, -0.0, 1e-300, 1e308, 0.5, 3.0, 1.0000001]),
    st.text(max_size=4),
    st.sampled_from(["", "CHN", "gnome-model", "kabsch", "affine", "yz", "x", "\x00", "\ud800", "jaw"]),
    st.lists(st.integers(min_value=-1, max_value=16), max_size=4),
    st.lists(st.floats(allow_nan=False, width=32), max_size=3),
    st.dictionaries(st.sampled_from(["RTMP", "LTMP", "FHC", "a"]), st.floats(-1, 2), max_size=3),
)


@st.composite
def mutated_files(draw, bases):
    """The bytes of a valid model file after one or two mutations of its values, structure or bytes."""
    document = copy.deepcopy(draw(st.sampled_from(bases)))
    for _ in range(draw(st.integers(min_value=1, max_value=2))):
        paths = list(paths_of(document))
        path = draw(st.sampled_from(paths[1:]))
        parent, key = at(document, path[:-1]), path[-1]
        operation = draw(st.sampled_from(["replace", "delete", "add", "scale", "shuffle", "copy"]))
        if operation == "replace":
            parent[key] = draw(JSON_VALUES)
        elif operation == "delete":
            del parent[key]
        elif operation == "add":
            if isinstance(parent, dict):
                parent[draw(st.sampled_from(["extra", "weights", "model", "alignment", "x"]))] = draw(JSON_VALUES)
            else:
                parent.insert(key, draw(JSON_VALUES))
        elif operation == "scale" and type(parent[key]) in (int, float):
            parent[key] = parent[key] * draw(st.sampled_from([0, -1, 2, 1 + 1e-7, 1e300]))
        elif operation == "shuffle" and isinstance(parent[key], list):
            parent[key] = draw(st.permutations(parent[key]))
        elif operation == "copy":
            parent[key] = copy.deepcopy(at(document, draw(st.sampled_from(paths))))
    data = json.dumps(document, indent=draw(st.sampled_from([None, 1]))).encode("utf-8", "surrogatepass")
    edit = draw(st.sampled_from(["none", "none", "byte", "insert", "cut", "duplicate key"]))
    if edit != "none":
        position = draw(st.integers(min_value=0, max_value=len(data) - 1))
        if edit == "byte":
            data = data[:position] + bytes([draw(st.integers(0, 255))]) + data[position + 1 :]
        elif edit == "insert":
            data = data[:position] + draw(st.binary(min_size=1, max_size=4)) + data[position:]
        elif edit == "cut":
            data = data[:position] + data[position + draw(st.integers(1, 40)) :]
        else:
            brace = data.find(b"{", position)
            if brace >= 0:
                key = draw(st.sampled_from([b"format", b"name", b"method", b"mean", b"score_std"]))
                data = data[: brace + 1] + b'"' + key + b'": 1, ' + data[brace + 1 :]
    return data


def base_documents():
    """Valid documents to mutate: guided cubic 3-D (weighted alignment) and plain linear 2-D (none)."""
    coords = make_coords(3)
    guided, axes = fit_study_model(coords, MARKERS, degree=3, n_components=3, guide_set=GUIDE_SETS[3])
    alignment = alignment_from_frames(make_frames(3))
    first = guided.to_dict(markers=MARKERS, n_dims=3, guide_axes=axes)
    first.update(model="guided-cubic", guide_set="paper", alignment=alignment, max_gap_frames=10)
    plain = Model(2, degree=1).fit(make_coords(2, n_frames=30).reshape(30, -1)).to_dict(n_dims=2)
    return [json.loads(json.dumps(first)), json.loads(json.dumps(plain))]


BASES = base_documents()


@settings(max_examples=FUZZ_EXAMPLES, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=mutated_files(BASES))
def test_a_mutated_model_file_is_a_model_file_error_or_a_model_that_round_trips(tmp_path_factory, data):
    folder = tmp_path_factory.mktemp("fuzz", numbered=True)
    path = folder / "model.json"
    path.write_bytes(data)
    document = strict_json(data)
    schema_valid = document is not None and not schema_errors(document)
    try:
        model = Model.load(path)
    except ModelFileError as error:
        assert str(error).startswith(f"{path}: ")
        if document is None:  # not strict JSON: any ModelFileError, as long as it never loads
            return
        if error.kind == "schema":
            assert not schema_valid, error
        elif error.kind == "consistency":
            assert schema_valid, error
        else:
            assert error.kind == "json" and has_unpaired_surrogate(document), error
        return
    assert schema_valid
    # Written again from the loaded model, the file loads to a model with the same output.
    again = folder / "again.json"
    guide_axes = [component["guide_axes"] for component in document["components"]]
    extra = {key: document[key] for key in model_file.TOP_OPTIONAL if key in document}
    model.save(again, markers=model.markers_, n_dims=model.n_dims_, guide_axes=guide_axes, extra=extra)
    # The same document, up to integers written where a number is read as a float.
    assert as_floats(json.loads(again.read_text())) == as_floats(document)
    reloaded = Model.load(again)
    X = np.random.default_rng(0).normal(scale=10.0, size=(20, model.n_vars_))
    with np.errstate(all="ignore"):
        np.testing.assert_array_equal(reloaded.transform(X), model.transform(X))
        # Each component at its training extremes (the scores of X may overflow in an extreme model).
        scores = np.vstack([np.diag(model.score_min_), np.diag(model.score_max_)])
        np.testing.assert_array_equal(reloaded.inverse_transform(scores), model.inverse_transform(scores))
