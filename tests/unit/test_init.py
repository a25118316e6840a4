"""gnome init and gnome.starter: a starter session config from the recordings themselves."""

import re
from pathlib import Path

import numpy as np
import pytest
import yaml
from samples import REDUCED_CORPUS
from sessions import MOCHA_OPTIONS, POS_CHANNEL_NAMES, write_mocha_session, write_pos_session

from gnome.cli import main
from gnome.config import load_config
from gnome.recording import Recording
from gnome.starter import (
    RIGID_TOLERANCE_MM,
    STILL_TOLERANCE_MM,
    dead_markers,
    distance_variation,
    marker_movement,
    recordings_entry,
    rigid_sets,
    rigid_tolerance,
    survey_session,
)
from gnome.reading import read_session
from gnome.synth import simulate_corpus, write_corpus

# Markers of the simulated face that move with the skull (the cheekbones follow the jaw by 4 %).
SKULL = {"RTMP", "LTMP", "FHC", "NSR", "RFH", "LFH", "NTIP", "RNOS", "LNOS", "RCHK", "LCHK"}
CHANNELS_OPTION = "channels={" + ", ".join(f"{k}: {v}" for k, v in POS_CHANNEL_NAMES.items()) + "}"


@pytest.fixture(scope="module")
def c3d_project(tmp_path_factory):
    folder = tmp_path_factory.mktemp("c3d-project")
    paths = write_corpus(simulate_corpus(**REDUCED_CORPUS), folder / "c3d", folder / "truth.csv")
    return folder, [str(p) for p in paths]


@pytest.fixture(scope="module")
def pos_project(tmp_path_factory):
    folder = tmp_path_factory.mktemp("pos-project")
    return folder, [str(p) for p in write_pos_session(folder / "pos")]


def init(*arguments):
    assert main(["init", *map(str, arguments)]) == 0


def written(path):
    """The config as written, and as the workflow completes it."""
    raw = yaml.safe_load(Path(path).read_text())
    return raw, load_config(raw, base_dir=Path(path).parent)


# ------------------------------------------------------------------ gnome init


def test_init_on_simulated_c3d_aligns_on_the_rigid_skull_markers(c3d_project, capsys):
    folder, paths = c3d_project
    output = folder / "config.yaml"
    init(*paths, "-o", output)
    raw, config = written(output)
    assert raw["corpus"] == {"simulate": False, "recordings": ["c3d/*.c3d"], "format": "c3d"}
    assert raw["alignment"]["method"] == "kabsch"
    head = raw["alignment"]["reference_markers"]
    # The study's four and only markers on the skull: not the jaw, which is rigid too but moves more.
    assert {"RTMP", "LTMP", "FHC", "NSR"} <= set(head) <= SKULL
    assert raw["cleaning"] == {"drop_markers": []}
    suggested = raw["guide_sets"]["suggested"]
    assert len(suggested) == 6 and config["n_components"] == 6
    guide_markers = [m for component in suggested for m in component["markers"]]
    assert not set(guide_markers) & set(head)
    text = output.read_text()
    assert "30 markers in 3-D at 100 Hz" in text
    assert re.search(r"#   RTMP +[0-9.]+  head reference", text)
    assert "kabsch" in capsys.readouterr().out


def test_init_on_ag501_takes_drops_the_dead_channels_and_the_still_head_sensors(pos_project):
    folder, paths = pos_project
    output = folder / "unnamed.yaml"
    init(*paths, "-o", output)
    raw, config = written(output)
    assert raw["corpus"]["recordings"] == ["pos/*.pos"] and raw["corpus"]["format"] == "pos"
    dead = [f"ch{k}" for k in range(9, 17)]
    assert raw["cleaning"]["drop_markers"] == [*dead, "ch1", "ch2"]
    assert raw["alignment"] == {"method": "none", "reference_markers": []}
    text = output.read_text()
    assert "#   ch9   no data: every sample is 0" in text
    assert "ch1, ch2 hold still" in text and "head-corrected" in text
    assert "name your sensors with a channel" in text
    guide_markers = {m for component in raw["guide_sets"]["suggested"] for m in component["markers"]}
    assert guide_markers <= {"ch3", "ch4", "ch5", "ch6", "ch7"}
    assert config["cleaning"]["drop_markers"] == [*dead, "ch1", "ch2"]


def test_init_keeps_the_channel_map_and_drops_the_head_sensors_by_name(pos_project):
    folder, paths = pos_project
    output = folder / "named.yaml"
    init(*paths, "--format", "pos", "--option", CHANNELS_OPTION, "-o", output)
    raw, _ = written(output)
    assert raw["corpus"]["options"] == {"channels": POS_CHANNEL_NAMES}
    assert raw["cleaning"]["drop_markers"] == ["HL", "HR"]
    assert raw["alignment"]["method"] == "none"
    assert "name your sensors" not in output.read_text()


def test_init_writes_names_that_look_like_numbers_as_strings(pos_project):
    folder, paths = pos_project
    output = folder / "numbers.yaml"
    channels = "channels={1: '0001', 2: '1e3', 3: 'nan', 4: 'true', 5: TT, 6: UL, 7: LL}"
    init(*paths, "--option", channels, "-o", output)
    raw, _ = written(output)
    assert raw["cleaning"]["drop_markers"] == ["0001", "1e3"]
    assert raw["corpus"]["options"]["channels"] == {1: "0001", 2: "1e3", 3: "nan", 4: "true", 5: "TT", 6: "UL", 7: "LL"}
    for component in raw["guide_sets"]["suggested"]:
        assert all(isinstance(m, str) for m in component["markers"]) and isinstance(component["name"], str)


def test_init_never_overwrites_without_force(pos_project, capsys):
    folder, paths = pos_project
    output = folder / "kept.yaml"
    output.write_text("# mine\n")
    with pytest.raises(SystemExit) as stopped:
        main(["init", *paths, "-o", str(output)])
    assert stopped.value.code == 2
    assert re.search(r"gnome init: error: .*kept.yaml exists; choose another file with -o, or replace it with --force",
                     capsys.readouterr().err)
    assert output.read_text() == "# mine\n"
    init(*paths, "-o", output, "--force")
    assert "guide_sets:" in output.read_text()


def test_init_of_a_folder_name_is_a_usage_error(pos_project, capsys):
    folder, paths = pos_project
    with pytest.raises(SystemExit) as stopped:
        main(["init", *paths, "-o", str(folder)])
    assert stopped.value.code == 2
    assert "is a folder; give the config file's name" in capsys.readouterr().err


def test_init_on_a_2d_head_corrected_table_does_not_take_two_tongue_sensors_for_the_head(tmp_path):
    path = write_mocha_session(tmp_path / "mocha")
    (tmp_path / "columns.yaml").write_text(yaml.safe_dump(MOCHA_OPTIONS))
    output = tmp_path / "config.yaml"
    init(path, "--format", "table", "--options", tmp_path / "columns.yaml", "-o", output)
    raw, config = written(output)
    assert raw["corpus"]["recordings"] == ["mocha/0001.ema"]
    assert raw["alignment"]["method"] == "none"
    assert "no 3 markers keep their pairwise distances" in output.read_text()
    assert config["n_components"] == len(raw["guide_sets"]["suggested"]) == 6


def test_init_with_a_missing_file_is_a_data_error(tmp_path, capsys):
    assert main(["init", str(tmp_path / "none.c3d"), "-o", str(tmp_path / "c.yaml")]) == 1
    assert "none.c3d': no such file" in capsys.readouterr().err
    assert not (tmp_path / "c.yaml").exists()


# ------------------------------------------------------------------ the survey


def moving_session(n_frames=400, seed=3):
    """A rigid triangle that moves by 5 mm, a marker that moves against it, one that holds still,
    one channel of zeros and one constant: coords (n_frames, 6, 3), marker names."""
    rng = np.random.default_rng(seed)
    time = np.arange(n_frames) / 100.0
    triangle = np.array([[0.0, 0.0, 0.0], [60.0, 0.0, 0.0], [30.0, 40.0, 10.0]])
    angle = 0.05 * np.sin(2 * np.pi * 0.7 * time)
    zero = 0 * angle
    rotation = np.stack(
        [
            np.stack([np.cos(angle), -np.sin(angle), zero], 1),
            np.stack([np.sin(angle), np.cos(angle), zero], 1),
            np.tile([0.0, 0.0, 1.0], (n_frames, 1)),
        ],
        1,
    )
    shift = 5.0 * np.column_stack([np.sin(2 * np.pi * 0.3 * time), np.cos(2 * np.pi * 0.4 * time), 0 * time])
    head = np.einsum("fij,mj->fmi", rotation, triangle) + shift[:, None, :]
    lip = head[:, 2:3, :] + np.array([0.0, -30.0, -40.0])
    lip[:, 0, 2] += 8.0 * np.sin(2 * np.pi * 3 * time)
    still = np.tile([10.0, 10.0, 10.0], (n_frames, 1, 1))
    zeros = np.zeros((n_frames, 1, 3))
    constant = np.tile([1.0, 2.0, 3.0], (n_frames, 1, 1))
    coords = np.concatenate([head, lip, still, zeros, constant], axis=1)
    coords[:, :3] += rng.normal(scale=0.1, size=(n_frames, 3, 3))
    coords[:, 4] += rng.normal(scale=0.05, size=(n_frames, 3))
    return coords, ["H1", "H2", "H3", "LIP", "STILL", "ZERO", "CONST"][: coords.shape[1]]


def test_distances_of_a_rigid_set_vary_by_the_noise_alone():
    coords, markers = moving_session()
    variation = distance_variation(coords[:, :4])
    # Two points with noise 0.1 mm per coordinate: their distance varies by about 0.1 * sqrt(2).
    assert variation[0, 1] == pytest.approx(0.1 * np.sqrt(2), rel=0.2)
    assert variation[0, 3] > 2.0
    np.testing.assert_allclose(variation, variation.T)
    assert rigid_sets(variation, tolerance=RIGID_TOLERANCE_MM, min_size=3) == [(0, 1, 2)]
    assert rigid_sets(variation, tolerance=0.05, min_size=3) == []
    assert rigid_tolerance(variation, range(4)) == pytest.approx(2 * variation[:3, :3][np.triu_indices(3, 1)].min())
    # Noise-free data: the floor is 0.1 mm at least.
    assert rigid_tolerance(np.zeros((3, 3)), range(3)) == pytest.approx(0.2)
    assert rigid_tolerance(variation, [0]) == RIGID_TOLERANCE_MM


def test_movement_is_the_rms_distance_from_the_mean_position():
    coords = np.zeros((4, 1, 3))
    coords[:, 0, 0] = [-1.0, 1.0, -1.0, 1.0]
    assert marker_movement(coords) == pytest.approx([1.0])


def test_dead_markers_name_why():
    coords, markers = moving_session()
    coords[:, 3] = np.nan
    recording = Recording(coords, markers, 100.0)
    assert dead_markers({"a": recording}) == {
        "LIP": "no valid sample",
        "ZERO": "every sample is 0",
        "CONST": "every sample is (1, 2, 3)",
    }


def test_survey_aligns_on_the_moving_rigid_set_and_drops_what_holds_no_data():
    coords, markers = moving_session()
    # A noise-free copy of the lip does not make the noise floor 0.
    extra = np.stack([coords[:, 3] + [20.0, 0.0, 0.0], coords[:, 3] * [1.0, 1.0, 0.5]], axis=1)
    coords = np.concatenate([coords[:, :4], extra, coords[:, 5:]], axis=1)
    markers = ["H1", "H2", "H3", "LIP", "LIP2", "LIP3", "ZERO", "CONST"]
    recordings = {"u1": Recording(coords[:200], markers, 100.0), "u2": Recording(coords[200:], markers, 100.0)}
    survey = survey_session(recordings, cleaning={"max_gap": 10})
    assert survey.dead == {"ZERO": "every sample is 0", "CONST": "every sample is (1, 2, 3)"}
    assert survey.still == []
    assert survey.method == "kabsch" and survey.head_markers == ["H1", "H2", "H3"]
    assert "keep their pairwise distances" in survey.reason
    assert set(m for group in survey.guides["markers"] for m in group) == {"LIP", "LIP2", "LIP3"}


def test_survey_of_head_corrected_data_uses_no_alignment():
    coords, markers = moving_session()
    # Head-corrected: the head triangle stands still, the lip moves.
    coords[:, :3] = coords[:1, :3] + np.random.default_rng(1).normal(scale=0.05, size=(len(coords), 3, 3))
    extra = np.stack([coords[:, 3] + [20.0, 0.0, 0.0], coords[:, 3] * [1.0, 1.0, 0.5]], axis=1)
    coords = np.concatenate([coords[:, :5], extra], axis=1)
    markers = ["H1", "H2", "H3", "LIP", "STILL", "LIP2", "LIP3"]
    survey = survey_session({"u": Recording(coords, markers, 100.0)}, cleaning={"max_gap": 10})
    assert survey.still == ["H1", "H2", "H3", "STILL"]
    assert all(survey.movement_mm[m] < STILL_TOLERANCE_MM for m in survey.still)
    assert survey.method == "none" and survey.head_markers == []
    assert survey.drop_markers == ["H1", "H2", "H3", "STILL"]


def test_survey_needs_two_markers_that_move(pos_project):
    folder, paths = pos_project
    recordings = read_session(paths, options={"channels": {1: "HL", 2: "HR", 5: "TT"}})
    with pytest.raises(ValueError, match=r"only 1 marker\(s\) \(TT\) move apart from the head markers and those that "
                                         r"hold still \(HL, HR\); a model needs 2"):
        survey_session(recordings, cleaning={"max_gap": 10})


def test_recordings_are_one_glob_only_when_it_matches_exactly_them(tmp_path):
    folder = tmp_path / "takes"
    folder.mkdir()
    for name in ("0021.pos", "0022.pos", "0023.pos", "notes.txt"):
        (folder / name).write_text("")
    both = [folder / "0021.pos", folder / "0022.pos", folder / "0023.pos"]
    assert recordings_entry(both, base_dir=tmp_path) == ["takes/*.pos"]
    assert recordings_entry(both, base_dir=folder) == ["*.pos"]
    assert recordings_entry(both[:2], base_dir=tmp_path) == ["takes/0021.pos", "takes/0022.pos"]
    elsewhere = tmp_path / "project"
    elsewhere.mkdir()
    assert recordings_entry(both[:1], base_dir=elsewhere) == [(folder / "0021.pos").resolve().as_posix()]
