"""The config: schema problems as one readable line each, defaults from the schema, what a short
session config derives, the cross-checks, and the markers and utterances checked against the data."""

import importlib.util
import inspect
import re
from pathlib import Path

import numpy as np
import pytest
import yaml
from jsonschema import Draft202012Validator

from gnome.clean import clean_session
from gnome.config import (
    ConfigError,
    check_markers,
    check_recordings,
    check_utterances,
    format_notes,
    load_config,
    load_schema,
    recording_paths,
    recordings_table,
)
from gnome.recording import Recording
from gnome.synth import MARKERS, simulate_corpus

REPO = Path(__file__).resolve().parents[2]
STUDY = yaml.safe_load((REPO / "config.yaml").read_text())

# The issue's ten-line session config for Carstens .pos takes.
POS_SESSION = """
corpus:
  recordings: ["pos/*.pos"]
  format: pos
  options:
    channels: {1: HL, 2: HR, 3: TB, 4: TD, 5: TT, 6: UL, 7: LL, 8: CH08}
cleaning:
  drop_markers: [HL, HR, CH08]
alignment:
  method: none
guide_sets:
  tongue-and-lips:
    - {name: tongue tip, markers: [TT]}
    - {name: tongue body, markers: [TB, TD]}
    - {name: lower lip, markers: [LL]}
    - {name: upper lip, markers: [UL]}
"""
EMA = {"alignment": {"method": "none"}}
TONGUE = [{"name": "tip", "markers": ["TT"]}, {"name": "body", "markers": ["TB"]}, {"name": "lips", "markers": ["LL"]}]


def load(raw, **kwargs):
    return load_config(raw, check_files=False, **kwargs)


def problems_of(raw, **kwargs):
    with pytest.raises(ConfigError) as caught:
        load(raw, **kwargs)
    return caught.value.problems


def session(**sections):
    return {"corpus": {"recordings": ["x.c3d"]}, **EMA, **sections}


# ----------------------------------------------------------------------------- the schema


def test_the_schema_is_a_valid_draft_2020_12_schema_with_a_description_for_every_key():
    schema = load_schema()
    Draft202012Validator.check_schema(schema)

    def walk(node, path):
        for key, sub in node.get("properties", {}).items():
            assert sub.get("description"), f"{path}.{key} has no description"
            walk(sub, f"{path}.{key}")
        for key in ("additionalProperties", "items"):
            if isinstance(node.get(key), dict):
                walk(node[key], f"{path}[]")

    walk(schema, "config")


def test_the_study_config_loads_unchanged_and_derives_nothing():
    config = load_config(STUDY, base_dir=REPO)
    assert config.notes == []
    for section, value in STUDY.items():
        if isinstance(value, dict) and section not in ("models", "guide_sets", "guide_candidates"):
            assert {k: config[section][k] for k in value} == value, section
        else:
            assert config[section] == value, section
    assert Draft202012Validator(load_schema()).is_valid(dict(config))


def test_load_config_does_not_modify_its_argument():
    raw = yaml.safe_load(POS_SESSION)
    before = yaml.safe_dump(raw)
    load(raw)
    assert yaml.safe_dump(raw) == before


# ----------------------------------------------------------------------------- defaults


def test_every_default_comes_from_the_schema_at_every_depth():
    config = load(session(cleaning={"drop_markers": ["X"]}, sweep={}))
    assert config["cleaning"]["max_gap_frames"] == 10
    assert config["cleaning"]["fill_method"] == "cubic"
    assert config["cleaning"]["drop_markers"] == ["X"]
    assert config["validation"] == {"scheme": "k-fold", "k": 5, "seed": 0, "bootstrap": 200}
    assert config["alignment"]["reference"] == "mean"
    assert config["alignment"]["residual_threshold_mm"] == 0.5
    assert config["corpus"]["format"] is None and config["corpus"]["segments"] is None
    assert config["sweep"] == {"guide_sets": [], "degrees": [], "alignments": []}
    assert config["figures"]["mesh_triangles"] is None
    assert config["claims"]["variance_tolerance"] == 0.02


def test_a_section_left_empty_in_yaml_takes_every_default():
    config = load(yaml.safe_load("corpus:\n  recordings: [x.c3d]\nalignment:\n  method: none\ncleaning:\n"))
    assert config["cleaning"]["max_gap_frames"] == 10


def test_the_simulation_defaults_are_those_of_the_simulator():
    defaults = load(session())["simulation"]
    signature = inspect.signature(simulate_corpus).parameters
    assert {key: tuple(v) if isinstance(v, list) else v for key, v in defaults.items()} == {
        key: tuple(signature[key].default) if isinstance(signature[key].default, (list, tuple)) else signature[key].default
        for key in defaults
    }


# ----------------------------------------------------------------------------- derivation


def test_the_issues_ten_line_pos_config_validates_and_derives_a_complete_config():
    config = load(yaml.safe_load(POS_SESSION))
    assert config["corpus"]["simulate"] is False
    assert config["models"] == {
        "plain-linear": {"degree": 1, "guide_set": None},
        "guided-linear": {"degree": 1, "guide_set": "tongue-and-lips"},
        "plain-cubic": {"degree": 3, "guide_set": None},
        "guided-cubic": {"degree": 3, "guide_set": "tongue-and-lips"},
    }
    assert config["n_components"] == 4
    assert config["claims"]["components"] == 4
    assert config["figures"]["extreme_components"] == 4
    assert config["guide_candidates"] == {
        "tongue tip": {"markers": ["TT"]},
        "tongue body": {"markers": ["TB", "TD"]},
        "lower lip": {"markers": ["LL"]},
        "upper lip": {"markers": ["UL"]},
    }
    assert config["alignment"]["reference"] == "mean"
    # Complete: every key of the schema is there, and the whole validates.
    assert set(load_schema()["properties"]) <= set(config)
    assert Draft202012Validator(load_schema()).is_valid(dict(config))
    assert [note.split(":")[0] for note in config.notes] == [
        "corpus.simulate",
        "models",
        "n_components",
        "claims.components",
        "figures.extreme_components",
        "guide_candidates",
    ]
    text = format_notes(config.notes)
    assert "guide set 'tongue-and-lips' (the config's only guide set)" in text
    assert "n_components: 4 (the length of guide set 'tongue-and-lips')" in text


def test_recordings_named_mean_they_are_read_and_none_mean_the_simulated_speaker():
    assert load(session())["corpus"]["simulate"] is False
    simulated = load({"alignment": {"reference_markers": ["RTMP", "LTMP", "FHC", "NSR"]}})
    assert simulated["corpus"]["simulate"] is True
    assert "corpus.simulate: true (no corpus.recordings)" in simulated.notes


def test_with_several_guide_sets_the_study_models_take_the_one_named_paper():
    config = load(session(guide_sets={"other": TONGUE[:2], "paper": TONGUE}))
    assert {m["guide_set"] for m in config["models"].values()} == {None, "paper"}
    assert config["n_components"] == 3
    assert "(the guide set named paper)" in config.notes[1]


def test_several_guide_sets_and_no_models_ask_for_the_models():
    problems = problems_of(session(guide_sets={"a": TONGUE, "b": TONGUE}))
    assert len(problems) == 1
    assert problems[0].startswith("config models: not given, and guide_sets holds 2 sets (a, b); name the models")


def test_without_a_guide_set_the_plain_models_alone_with_six_components():
    config = load(session())
    assert list(config["models"]) == ["plain-linear", "plain-cubic"]
    assert config["n_components"] == 6
    assert config["claims"]["components"] == 6
    assert config["figures"]["extreme_components"] == 5
    assert config["guide_candidates"] == {}
    assert "n_components: 6 (no model is guided)" in config.notes


def test_n_components_follows_the_shortest_guide_set_of_the_guided_models():
    models = {"a": {"degree": 1, "guide_set": "long"}, "b": {"degree": 3, "guide_set": "short"}}
    config = load(session(guide_sets={"long": TONGUE, "short": TONGUE[:2]}, models=models))
    assert config["n_components"] == 2
    assert "the shortest of the guide sets 'long' (3), 'short' (2)" in "\n".join(config.notes)


def test_guide_candidates_are_the_guided_cubic_models_guide_set_when_models_differ():
    other = [{"name": "x", "markers": ["A"], "axes": "yz"}, *TONGUE]
    models = {"guided-linear": {"degree": 1, "guide_set": "other"}, "guided-cubic": {"degree": 3, "guide_set": "main"}}
    config = load(session(guide_sets={"other": other, "main": TONGUE}, models=models))
    assert list(config["guide_candidates"]) == ["tip", "body", "lips"]
    config = load(session(guide_sets={"other": other}, models={"m": {"degree": 1, "guide_set": "other"}}))
    assert config["guide_candidates"]["x"] == {"markers": ["A"], "axes": "yz"}


def test_repeated_component_names_give_numbered_guide_candidates():
    repeated = [{"name": "jaw", "markers": ["A"]}, {"name": "jaw", "markers": ["B"], "axes": "z"}]
    config = load(session(guide_sets={"g": repeated}))
    assert config["guide_candidates"] == {"1 jaw": {"markers": ["A"]}, "2 jaw": {"markers": ["B"], "axes": "z"}}


def test_extreme_components_are_at_most_five():
    six = [{"name": f"c{k}", "markers": [f"M{k}"]} for k in range(6)]
    assert load(session(guide_sets={"g": six}))["figures"]["extreme_components"] == 5


def test_what_a_config_gives_is_never_replaced_by_a_derivation():
    config = load(session(guide_sets={"g": TONGUE}, n_components=2, claims={"components": 2},
                          figures={"extreme_components": 1}, guide_candidates={}, corpus={"simulate": False, "recordings": ["x.c3d"]}))
    assert (config["n_components"], config["claims"]["components"], config["figures"]["extreme_components"]) == (2, 2, 1)
    assert config["guide_candidates"] == {}
    assert [note.split(":")[0] for note in config.notes] == ["models"]


def test_a_guide_set_of_one_component_cannot_derive_the_claims():
    problems = problems_of(session(guide_sets={"g": TONGUE[:1]}))
    assert problems == [
        "config claims.components: derived from n_components (1), but the claims compare models at 2 "
        "components or more; set n_components to 2 or more"
    ]


# ----------------------------------------------------------------------------- schema messages


def test_every_schema_problem_is_one_readable_line():
    raw = yaml.safe_load(
        """
corpus: {format: posx, recording: [a.pos]}
cleaning: {drop_markers: [0021, yes], fill_method: spline}
n_components: six
validation: {k: 1}
models: {"my model": {degree: 9, guide_set: null}}
guide_sets:
  g:
    - {name: jaw, markers: [CHN, CHN], axes: xw}
    - {name: lips}
figures: {mesh_triangles: [[A, B]]}
"""
    )
    problems = problems_of(raw)
    expected = [
        r"config cleaning.drop_markers\[0\]: holds 17, a number; expected a string \(names must be quoted, e.g. '0021'",
        r"config cleaning.drop_markers\[1\]: holds true, a boolean; expected a string \(names must be quoted",
        r"config cleaning.fill_method: 'spline' is not one of cubic, pchip$",
        r"config corpus: unknown key 'recording' \(did you mean 'recordings'\? allowed: simulate, recordings, format",
        r"config corpus.format: 'posx' is not one of c3d, trc, vicon-csv, pos, mview, table$",
        r"config figures.mesh_triangles\[0\]: has 2 items; expected at least 3$",
        r"config guide_sets.g\[0\].axes: 'xw' is not axis letters \(one to three of x, y, z, e.g. 'yz'\)$",
        r"config guide_sets.g\[0\].markers: 'CHN' appears more than once$",
        r"config guide_sets.g\[1\]: lacks the key 'markers'$",
        r"config models: 'my model' is not a valid name \(letters, digits, '_' and '-' only: it names files\)$",
        r"config models\['my model'\].degree: 9 is more than the maximum, 5$",
        r"config n_components: holds 'six', a string; expected a whole number$",
        r"config validation.k: 1 is less than the minimum, 2$",
    ]
    assert len(problems) == len(expected), "\n".join(problems)
    for pattern in expected:
        assert any(re.search(pattern, line) for line in problems), (pattern, problems)
    assert all("\n" not in line and "Failed validating" not in line for line in problems)


def test_the_error_joins_its_problems_one_per_line():
    with pytest.raises(ConfigError, match=r"^config corpus.format: 'posx' is not one of c3d, trc, vicon-csv, pos, mview, table$"):
        load(session(corpus={"recordings": ["x.pos"], "format": "posx"}))
    with pytest.raises(ValueError, match=r"unknown key 'recording'.*\n.*'posx' is not one of"):
        load({"corpus": {"recording": [], "format": "posx"}})


def test_an_unknown_section_is_named_with_the_sections_allowed():
    with pytest.raises(ConfigError, match=r"^config: unknown section 'guidesets' \(did you mean 'guide_sets'\? allowed: corpus,"):
        load(session(guidesets={}))


def test_a_name_key_read_as_a_number_must_be_quoted():
    raw = yaml.safe_load("guide_sets: {21: [{name: a, markers: [A]}]}\nmodels: {m: {degree: 1, guide_set: null}}")
    with pytest.raises(ConfigError, match=r"config guide_sets: the key 21 is not a name \(names must be quoted, e.g. '0021'\)"):
        load({**session(), **raw})


def test_a_guide_marker_read_as_a_number_says_to_quote_it():
    raw = yaml.safe_load("guide_sets: {g: [{name: a, markers: [0021]}, {name: b, markers: ['0022']}]}")
    with pytest.raises(ConfigError, match=r"guide_sets.g\[0\].markers\[0\]: holds 17, a number; expected a string \(names must be quoted, e.g. '0021'"):
        load({**session(), **raw})


def test_a_config_that_is_not_a_mapping_is_refused():
    with pytest.raises(ConfigError, match=r"^config: holds a list; expected a mapping of sections"):
        load_config([1, 2])


def test_empty_lists_and_mappings_are_named():
    problems = problems_of(session(guide_sets={"g": []}, models={}))
    assert "config guide_sets.g: is empty; expected at least 1 item" in problems
    assert "config models: is empty; expected at least 1 entry" in problems


# ----------------------------------------------------------------------------- cross-checks


def test_a_guide_set_shorter_than_n_components_is_refused():
    with pytest.raises(ConfigError, match=r"config models.guided-linear: guide set 'g' has 3 components but n_components is 4"):
        load(session(guide_sets={"g": TONGUE}, n_components=4, claims={"components": 2}, figures={"extreme_components": 1}))


def test_more_components_compared_or_drawn_than_fitted_are_refused():
    problems = problems_of(session(n_components=3, claims={"components": 4}, figures={"extreme_components": 5}))
    assert problems == [
        "config claims.components: 4 exceeds n_components (3)",
        "config figures.extreme_components: 5 exceeds n_components (3)",
    ]


def test_a_model_or_sweep_naming_a_guide_set_that_does_not_exist_is_refused():
    problems = problems_of(
        session(
            guide_sets={"g": TONGUE},
            models={"m": {"degree": 1, "guide_set": "nope"}},
            sweep={"guide_sets": ["plain", "g", "gone"], "degrees": [1], "alignments": ["none"]},
        )
    )
    assert "config models.m.guide_set: 'nope' is not a guide set (guide sets are: g)" in problems
    assert "config sweep.guide_sets[2]: 'gone' is not a guide set (guide sets are: plain, g)" in problems


def test_a_sweep_needs_all_three_lists():
    with pytest.raises(ConfigError, match=r"config sweep.alignments: is empty, but sweep.guide_sets is not"):
        load(session(sweep={"guide_sets": ["plain"], "degrees": [1]}))


def test_alignment_without_reference_markers_names_the_key_and_the_remedy():
    with pytest.raises(
        ConfigError,
        match=r"^config alignment.method: 'kabsch' \(the default\) needs head reference markers, and "
        r"alignment.reference_markers names none; .* or set method: none for head-corrected data",
    ):
        load({"corpus": {"recordings": ["x.c3d"]}})
    with pytest.raises(ConfigError, match=r"^config alignment.method: 'umeyama' needs head reference markers"):
        load({"corpus": {"recordings": ["x.c3d"]}, "alignment": {"method": "umeyama"}})
    with pytest.raises(ConfigError, match=r"config sweep.alignments\[0\]: 'kabsch' needs head reference markers"):
        load(session(sweep={"guide_sets": ["plain"], "degrees": [1], "alignments": ["kabsch", "none"]}))


def test_too_few_reference_markers_and_mismatched_weights_are_refused():
    with pytest.raises(ConfigError, match=r"method 'affine' needs at least 4 reference markers \(3 for 2-D data\), got 2"):
        load({"corpus": {"recordings": ["x.c3d"]}, "alignment": {"method": "affine", "reference_markers": ["A", "B"]}})
    problems = problems_of(
        {"corpus": {"recordings": ["x.c3d"]},
         "alignment": {"method": "weighted", "reference_markers": ["A", "B", "C"], "weights": {"A": 1, "Z": 2}}}
    )
    assert problems == [
        "config alignment.weights: 'Z' is not a reference marker (alignment.reference_markers: A, B, C)",
        "config alignment.weights: method 'weighted' needs a weight for each reference marker; none for B, C",
    ]
    with pytest.raises(ConfigError, match=r"config alignment.weights: method 'kabsch' weighs the reference markers equally"):
        load({"corpus": {"recordings": ["x.c3d"]}, "alignment": {"reference_markers": ["A", "B", "C"], "weights": {"A": 1}}})


def test_markers_and_utterances_both_kept_and_dropped_are_refused():
    problems = problems_of(
        {"corpus": {"recordings": ["x.c3d"]},
         "alignment": {"reference_markers": ["A", "B", "C"]},
         "cleaning": {"keep_markers": ["D"], "drop_markers": ["A", "D"], "keep_utterances": ["u"], "drop_utterances": ["u"]}}
    )
    assert problems == [
        "config cleaning.drop_markers: 'A' is a head reference marker (alignment.reference_markers), which cleaning always keeps",
        "config cleaning.drop_markers: 'D' is also in cleaning.keep_markers",
        "config cleaning.drop_utterances: 'u' is also in cleaning.keep_utterances",
    ]


def test_segments_must_name_one_way_of_cutting():
    with pytest.raises(ConfigError, match=r"config corpus.segments: names neither tier"):
        load(session(corpus={"recordings": ["x.c3d"], "segments": {"labels": ["a"]}}))
    with pytest.raises(ConfigError, match=r"config corpus.segments: names both tier and intervals"):
        load(session(corpus={"recordings": ["x.c3d"], "segments": {"tier": "word", "intervals": "i.csv"}}))


def test_simulate_and_recordings_must_agree():
    with pytest.raises(ConfigError, match=r"config corpus.simulate: true, but corpus.recordings names files"):
        load(session(corpus={"simulate": True, "recordings": ["x.c3d"]}))
    with pytest.raises(ConfigError, match=r"config corpus.recordings: names no files, and corpus.simulate is false"):
        load(session(corpus={"simulate": False}))


# ----------------------------------------------------------------------------- files


def test_recordings_are_matched_in_the_base_folder(tmp_path):
    (tmp_path / "pos").mkdir()
    for name in ("0022.pos", "0021.pos"):
        (tmp_path / "pos" / name).write_bytes(b"")
    config = load_config(yaml.safe_load(POS_SESSION), base_dir=tmp_path)
    assert recording_paths(config, base_dir=tmp_path) == ["pos/0021.pos", "pos/0022.pos"]


def test_missing_files_are_named_with_the_key(tmp_path):
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    (tmp_path / "a" / "take.c3d").write_bytes(b"")
    (tmp_path / "b" / "take.c3d").write_bytes(b"")
    raw = session(corpus={"recordings": ["pos/*.pos", "gone.c3d", "a/*.c3d", "b/take.c3d"],
                          "segments": {"intervals": "intervals.csv"}, "truth": "truth.csv"})
    with pytest.raises(ConfigError) as caught:
        load_config(raw, base_dir=tmp_path)
    where = tmp_path.resolve()
    assert caught.value.problems == [
        f"config corpus.recordings[0]: the pattern 'pos/*.pos' matches no file (in {where})",
        f"config corpus.recordings[1]: no such file 'gone.c3d' (in {where})",
        "config corpus.recordings: a/take.c3d and b/take.c3d would both be utterance 'take'",
        f"config corpus.segments.intervals: no such file 'intervals.csv' (in {where})",
        f"config corpus.truth: no such file 'truth.csv' (in {where})",
    ]
    load_config(raw, base_dir=tmp_path, check_files=False)


# ----------------------------------------------------------------------------- against the recordings


def study_config():
    return load_config(STUDY, base_dir=REPO)


def test_the_study_config_fits_the_simulated_markers():
    assert check_markers(study_config(), {"a.c3d": list(MARKERS), "b.c3d": list(MARKERS)}, n_dims=3) == []


def test_a_marker_missing_from_every_recording_is_named_with_its_key():
    markers = [m for m in MARKERS if m not in ("CHN", "FHC")]
    problems = check_markers(study_config(), {"a.c3d": markers})
    listed = ", ".join(markers)
    assert problems[0] == f"config alignment.reference_markers: marker 'FHC' is not in the recordings (markers are: {listed})"
    assert f"config guide_sets.paper[2] 'jaw retract/advance': marker 'CHN' is not in the recordings (markers are: {listed})" in problems
    # The study's candidates repeat its guide set's components: reported once, under the guide set.
    assert not any(line.startswith("config guide_candidates") for line in problems)


def test_a_marker_missing_from_some_recordings_names_those_files():
    files = {f"{k}.c3d": list(MARKERS) for k in range(8)}
    for k in range(1, 8):
        files[f"{k}.c3d"] = [m for m in MARKERS if m != "ULR"]
    problems = check_markers(study_config(), files)
    assert problems == [
        "config guide_sets.upper-lip-fifth[4] 'upper lip raise': marker 'ULR' is missing from 7 of 8 recordings: "
        "1.c3d, 2.c3d, 3.c3d, 4.c3d, 5.c3d and 2 more",
    ]


def test_weights_keep_drop_and_mesh_markers_are_checked():
    raw = session(
        alignment={"method": "weighted", "reference_markers": ["A", "B", "C"], "weights": {"A": 1, "B": 1, "C": 1}},
        cleaning={"keep_markers": ["K"], "drop_markers": ["D", "LL"]},
        guide_sets={"g": TONGUE},
        figures={"mesh_triangles": [["TT", "TB", "Q"]]},
    )
    problems = check_markers(load(raw), {"x.c3d": ["A", "B", "TT", "TB", "LL"]})
    known = "(markers are: A, B, TT, TB, LL)"
    assert problems == [
        f"config alignment.reference_markers: marker 'C' is not in the recordings {known}",
        f"config alignment.weights: marker 'C' is not in the recordings {known}",
        "config guide_sets.g[2] 'lips': marker 'LL' is dropped by cleaning.drop_markers",
        f"config cleaning.keep_markers: marker 'K' is not in the recordings {known}",
        f"config cleaning.drop_markers: marker 'D' is not in the recordings {known}",
        f"config figures.mesh_triangles[0]: marker 'Q' is not in the recordings {known}",
    ]


def test_reference_markers_too_few_for_the_dimensions_and_lateral_axes_in_2d_are_refused():
    raw = {"corpus": {"recordings": ["x.c3d"]}, "alignment": {"reference_markers": ["A", "B"]},
           "guide_sets": {"g": [{"name": "jaw", "markers": ["J"], "axes": "xz"}, {"name": "lip", "markers": ["L"]}]}}
    config = load(raw)
    markers = {"x.c3d": ["A", "B", "J", "L"]}
    assert check_markers(config, markers, n_dims=3) == [
        "config alignment.reference_markers: method 'kabsch' needs at least 3 reference markers in 3-D, got 2 (A, B)"
    ]
    assert check_markers(config, markers, n_dims=2) == [
        "config guide_sets.g[0] 'jaw': axes 'xz' name x (lateral), but the recordings are 2-D "
        "(midsagittal: y anterior, z vertical)"
    ]


def test_utterances_named_in_config_are_checked():
    raw = session(cleaning={"keep_utterances": ["ada"], "drop_utterances": ["0021"]},
                  alignment={"method": "none", "reference": "frame", "reference_frame": 50})
    problems = check_utterances(load(raw), {"ada": 40, "idi": 60})
    assert problems == [
        "config cleaning.drop_utterances: utterance '0021' is not in the recordings (utterances are: ada, idi)",
        "config alignment.reference_frame: 50 is not a frame of utterance 'ada' (frames 0 to 39)",
    ]
    raw["alignment"]["reference_utterance"] = "odo"
    assert "config alignment.reference_utterance: utterance 'odo' is not in the recordings" in check_utterances(
        load(raw), {"ada": 40}
    )[1]


def test_the_recordings_table_has_a_row_per_utterance_and_drives_the_checks():
    rng = np.random.default_rng(0)
    recordings = {
        "0021": Recording(rng.normal(size=(30, 3, 3)), ["TT", "TB", "LL"], 250.0, source="pos/0021.pos"),
        "0022": Recording(rng.normal(size=(20, 2, 3)), ["TT", "TB body"], 250.0, source="pos/0022.pos"),
    }
    table = recordings_table(recordings)
    assert table.to_dict("records") == [
        {"file": "pos/0021.pos", "utterance": "0021", "n_frames": 30, "rate_hz": 250.0, "n_dims": 3, "markers": '["TT", "TB", "LL"]'},
        {"file": "pos/0022.pos", "utterance": "0022", "n_frames": 20, "rate_hz": 250.0, "n_dims": 3, "markers": '["TT", "TB body"]'},
    ]
    config = load(session(guide_sets={"g": TONGUE}, cleaning={"keep_utterances": ["0023"]}))
    assert check_recordings(config, table) == [
        "config guide_sets.g[1] 'body': marker 'TB' is missing from 1 of 2 recordings: pos/0022.pos",
        "config guide_sets.g[2] 'lips': marker 'LL' is missing from 1 of 2 recordings: pos/0022.pos",
        "config cleaning.keep_utterances: utterance '0023' is not in the recordings (utterances are: 0021, 0022)",
    ]


def test_a_reference_marker_missing_from_the_data_is_not_called_a_marker_to_keep():
    rng = np.random.default_rng(0)
    recordings = {"a": Recording(rng.normal(size=(20, 3, 3)), ["A", "B", "C"], 100.0)}
    with pytest.raises(ValueError, match=r"^head reference markers \['FHC'\] are not in the recordings \(markers are: A, B, C\)$"):
        clean_session(recordings, max_gap=5, reference_markers=["A", "FHC"])
    with pytest.raises(ValueError, match=r"^markers to keep \['K'\] are not in the recordings"):
        clean_session(recordings, max_gap=5, reference_markers=["A"], keep_markers=["K"])
    with pytest.raises(ValueError, match=r"head reference markers \['A'\] are always kept, but are also to drop"):
        clean_session(recordings, max_gap=5, reference_markers=["A"], drop_markers=["A"])
    kept = clean_session(recordings, max_gap=5, reference_markers=["A"], drop_markers=["B"])
    assert kept.markers == ["A", "C"]


# ----------------------------------------------------------------------------- the reference page


def test_the_generated_config_reference_is_current():
    spec = importlib.util.spec_from_file_location("make_config_reference", REPO / "docs" / "make_config_reference.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    page = (REPO / "docs" / "config-reference.md").read_text(encoding="utf-8")
    assert page == module.render(load_schema()), "run: .venv/bin/python docs/make_config_reference.py"
