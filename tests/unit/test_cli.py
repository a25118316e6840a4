"""The gnome command: fit, encode, decode and their flags, messages and exit codes."""

import json
import re

import numpy as np
import pandas as pd
import pytest
import yaml
from samples import REDUCED_CORPUS
from sessions import POS_CHANNEL_NAMES, POS_CONFIG, write_pos_session

from gnome.alignment import align_frames
from gnome.cli import EXIT_CODES, build_parser, main
from gnome.clean import clean_session
from gnome.files import read_table
from gnome.frames import Frames
from gnome.io import read_recording
from gnome.model import Model
from gnome.reading import read_session
from gnome.synth import simulate_corpus, write_corpus

REFERENCE = ["RTMP", "LTMP", "FHC", "NSR"]
CHANNELS = "channels={" + ", ".join(f"{k}: {v}" for k, v in POS_CHANNEL_NAMES.items()) + "}"


@pytest.fixture(scope="module")
def session(tmp_path_factory):
    folder = tmp_path_factory.mktemp("session")
    consonants = ["d", "p", "l"]
    corpus = simulate_corpus(**{**REDUCED_CORPUS, "consonants": consonants, "reliable_consonants": consonants})
    paths = write_corpus(corpus, folder / "c3d", folder / "truth.csv")
    guides = folder / "guides.yaml"
    guides.write_text(
        yaml.safe_dump(
            {
                "jaw": [
                    {"name": "jaw", "markers": ["CHN", "RCHN", "LCHN"]},
                    {"name": "lips", "markers": ["RMC", "LMC"]},
                ]
            }
        )
    )
    return folder, [str(p) for p in paths], guides


@pytest.fixture(scope="module")
def pos_project(tmp_path_factory):
    """The issue's AG501 session (0021.pos, 0022.pos) with its minimal config beside it."""
    folder = tmp_path_factory.mktemp("pos-project")
    paths = [str(p) for p in write_pos_session(folder / "pos")]
    (folder / "config.yaml").write_text(POS_CONFIG)
    return folder, paths


def usage_error(argv, capsys):
    """Run a command that must stop with a usage error; its stderr."""
    with pytest.raises(SystemExit) as stopped:
        main(argv)
    assert stopped.value.code == 2
    err = capsys.readouterr().err
    assert "usage: gnome" in err and "Traceback" not in err
    return err


def data_error(argv, capsys):
    """Run a command that must stop with a data error; its stderr."""
    assert main(argv) == 1
    err = capsys.readouterr().err
    assert "Traceback" not in err
    return err


# ------------------------------------------------------------------ fit, encode, decode


def test_fit_encode_decode(session, tmp_path, capsys):
    folder, paths, guides = session
    model_path = tmp_path / "model.json"
    code = main(["fit", *paths, "--guides", str(guides), "--degree", "3",
                 "--reference-markers", *REFERENCE, "-o", str(model_path)])
    assert code == 0, capsys.readouterr().err
    document = json.loads(model_path.read_text())
    # --components defaults to the guide set's length.
    assert [c["name"] for c in document["components"]] == ["jaw", "lips"]
    assert document["alignment"]["reference_markers"] == REFERENCE
    assert document["max_gap_frames"] == 10
    assert main(["encode", str(model_path), paths[0], "-o", str(tmp_path / "p.csv")]) == 0
    table = pd.read_csv(tmp_path / "p.csv")
    assert list(table.columns) == ["recording", "frame", "time_s", "jaw", "lips"]
    assert table["time_s"].iloc[1] == pytest.approx(0.01)
    # Decoding the jaw alone moves the chin and leaves the forehead (bone, which follows the jaw
    # only by the skin motion around it) nearly where it was.
    table[["recording", "frame", "time_s", "jaw"]].to_csv(tmp_path / "jaw.csv", index=False)
    assert main(["decode", str(model_path), str(tmp_path / "jaw.csv"), "-o", str(tmp_path / "jaw.c3d")]) == 0
    decoded = read_recording(tmp_path / "jaw.c3d")
    assert decoded.rate_hz == pytest.approx(100.0)
    chin = decoded.markers.index("CHN")
    forehead = decoded.markers.index("FHC")
    chin_range = np.ptp(decoded.coords[:, chin, 2])
    assert chin_range > 5.0
    assert np.ptp(decoded.coords[:, forehead, :], axis=0).max() < 0.05 * chin_range


def test_data_errors_exit_1_with_a_message(session, tmp_path, capsys):
    folder, paths, guides = session
    err = data_error(["encode", str(tmp_path / "none.json"), paths[0], "-o", str(tmp_path / "p.csv")], capsys)
    assert "gnome encode: error: " in err and "none.json: no such model file" in err
    model_path = tmp_path / "plain.json"
    assert main(["fit", *paths, "--degree", "1", "--components", "2", "--reference-markers", *REFERENCE,
                 "-o", str(model_path)]) == 0
    (tmp_path / "bad.csv").write_text("recording,frame,elbow\nx,0,1.0\n")
    err = data_error(["decode", str(model_path), str(tmp_path / "bad.csv"), "-o", str(tmp_path / "o.c3d")], capsys)
    assert "bad.csv: has no column named after a component" in err
    assert not (tmp_path / "o.c3d").exists()
    err = data_error(["decode", str(model_path), str(tmp_path / "none.csv"), "-o", str(tmp_path / "o.c3d")], capsys)
    assert "none.csv: no such parameters file" in err
    err = data_error(["fit", *paths, "--guides", str(guides), "--guide-set", "nope", "-o", str(model_path)], capsys)
    assert "has no guide set 'nope' (guide sets are: jaw)" in err
    err = data_error(["fit", *paths, "--guides", str(tmp_path / "g.yaml"), "-o", str(model_path)], capsys)
    assert "g.yaml: no such guide file" in err
    err = data_error(["fit", *paths, "--reference-markers", "RTMP", "LTMP", "EAR", "-o", str(model_path)], capsys)
    assert "EAR" in err
    err = data_error(["fit", str(tmp_path / "none.c3d"), "-o", str(model_path)], capsys)
    assert re.search(r"recording file '.*none.c3d': no such file", err)


def test_a_file_of_unknown_format_names_the_format_flag(session, tmp_path, capsys):
    folder, paths, _ = session
    renamed = tmp_path / "take.xyz"
    renamed.write_text("0 1 2 3\n")
    err = data_error(["fit", str(renamed), "-o", str(tmp_path / "m.json")], capsys)
    assert re.search(r"cannot tell the format .*pass format= \(config corpus.format, gnome --format; one of: c3d", err)


# ------------------------------------------------------------------ reader flags


def test_a_plain_fit_on_unnamed_channels_warns_of_dead_still_and_unnamed_channels(pos_project, tmp_path, capsys):
    folder, paths = pos_project
    assert main(["fit", *paths, "--degree", "1", "-o", str(tmp_path / "m.json")]) == 0
    err = capsys.readouterr().err
    dead = "; ".join(f"ch{k}: every sample is 0" for k in range(9, 17))
    assert f"gnome fit: warning: markers without data are in the model ({dead}); drop them with --drop-markers" in err
    assert re.search(r"markers that hold still \(RMS movement below 0.5 mm\) are in the model: ch1, ch2;", err)
    assert "the channels have the reader's names (ch1, ch2, ch3," in err and "--option channels=" in err


def test_option_names_the_channels_and_drop_markers_leaves_some_out(pos_project, tmp_path, capsys):
    folder, paths = pos_project
    model_path = tmp_path / "m.json"
    assert main(["fit", *paths, "--format", "pos", "--option", CHANNELS, "--drop-markers", "HL", "HR", "CH08",
                 "--degree", "1", "--components", "3", "-o", str(model_path)]) == 0
    assert capsys.readouterr().err == ""
    document = json.loads(model_path.read_text())
    assert document["markers"] == ["TB", "TD", "TT", "UL", "LL"]
    assert document.get("alignment") is None


def test_options_file_and_option_flags_combine_the_last_winning(pos_project, tmp_path, capsys):
    folder, paths = pos_project
    (tmp_path / "options.yaml").write_text("channels: {1: HL, 2: HR, 3: TB}\n")
    model_path = tmp_path / "m.json"
    assert main(["fit", *paths, "--options", str(tmp_path / "options.yaml"),
                 "--option", "channels={3: TB, 5: TT, 6: UL}",
                 "--degree", "1", "--components", "2", "-o", str(model_path)]) == 0
    assert json.loads(model_path.read_text())["markers"] == ["TB", "TT", "UL"]


def test_options_file_errors_are_data_errors(pos_project, tmp_path, capsys):
    folder, paths = pos_project
    err = data_error(["fit", *paths, "--options", str(tmp_path / "none.yaml"), "-o", str(tmp_path / "m.json")], capsys)
    assert "none.yaml: no such options file" in err
    (tmp_path / "list.yaml").write_text("- TT\n- UL\n")
    err = data_error(["fit", *paths, "--options", str(tmp_path / "list.yaml"), "-o", str(tmp_path / "m.json")], capsys)
    assert "list.yaml: an options file is a mapping of reader options" in err
    (tmp_path / "bad.yaml").write_text("channels: {1: TT\n")
    err = data_error(["fit", *paths, "--options", str(tmp_path / "bad.yaml"), "-o", str(tmp_path / "m.json")], capsys)
    assert "bad.yaml: not valid YAML" in err


def test_malformed_option_flags_are_usage_errors(pos_project, tmp_path, capsys):
    folder, paths = pos_project
    out = str(tmp_path / "m.json")
    err = usage_error(["fit", *paths, "--option", "channels", "-o", out], capsys)
    assert "argument --option: 'channels' is not KEY=VALUE" in err
    err = usage_error(["fit", *paths, "--option", "channels={1: TT", "-o", out], capsys)
    assert "'channels={1: TT': the value is not valid YAML" in err
    err = usage_error(["fit", *paths, "--option", "chanels={1: TT}", "-o", out], capsys)
    assert "format 'pos' has no option 'chanels' (its options: channels, drop" in err and "check --option" in err
    err = usage_error(["fit", *paths, "--format", "wav", "-o", out], capsys)
    assert "argument --format: invalid choice: 'wav'" in err
    err = usage_error(["fit", *paths, "--axes", "lateral", "-o", out], capsys)
    assert "argument --axes: 'lateral' is not a mapping" in err
    err = usage_error(["fit", *paths, "--axes", "{lateral: +y, anterior: +y, vertical: +z}", "-o", out], capsys)
    assert "argument --axes: --axes: recording axis y is given twice" in err


def test_axes_turn_the_recordings_before_fitting(pos_project, tmp_path, capsys):
    folder, paths = pos_project
    common = ["--option", "channels={3: TB, 4: TD, 5: TT, 6: UL, 7: LL}", "--degree", "1", "--components", "2"]
    assert main(["fit", *paths, *common, "-o", str(tmp_path / "default.json")]) == 0
    assert main(["fit", *paths, *common, "--axes", "{lateral: +x, anterior: +y, vertical: +z}",
                 "-o", str(tmp_path / "as-is.json")]) == 0
    default = Model.load(tmp_path / "default.json").mean_.reshape(-1, 3)
    as_is = Model.load(tmp_path / "as-is.json").mean_.reshape(-1, 3)
    # Carstens' x is anterior and y lateral: by default the columns come lateral, anterior, vertical.
    np.testing.assert_allclose(default, as_is[:, [1, 0, 2]])


# ------------------------------------------------------------------ --config


def test_a_session_config_fits_and_encodes_new_takes_as_the_workflow_reads_them(pos_project, tmp_path, capsys):
    folder, paths = pos_project
    config = str(folder / "config.yaml")
    model_path = tmp_path / "tongue.json"
    assert main(["fit", "--config", config, "--guide-set", "tongue-and-lips", "--degree", "1",
                 "-o", str(model_path)]) == 0, capsys.readouterr().err
    document = json.loads(model_path.read_text())
    # The channel map and drop_markers apply: no head sensor, no dead or failing channel.
    assert document["markers"] == ["TB", "TD", "TT", "UL", "LL"]
    assert [c["name"] for c in document["components"]] == ["tongue tip", "tongue body", "lower lip", "upper lip"]
    assert document["alignment"] is None
    # Without the config the take's channels are ch1, ch2, ...: the model's markers are not there.
    err = data_error(["encode", str(model_path), paths[1], "-o", str(tmp_path / "p.csv")], capsys)
    assert "lacks the model's markers ['TB', 'TD', 'TT', 'UL', 'LL']" in err
    assert main(["encode", str(model_path), paths[1], "--config", config, "-o", str(tmp_path / "p.csv")]) == 0
    table = read_table(tmp_path / "p.csv")
    assert set(table["recording"]) == {"0022"}
    # The scores are those of the frames as the workflow reads them.
    recordings = read_session([paths[1]], format="pos", options={"channels": POS_CHANNEL_NAMES})
    take = clean_session(recordings, max_gap=10, drop_markers=["HL", "HR", "CH08"], selection_method="greedy")
    expected = Model.load(model_path).transform(take.coords.reshape(len(take.coords), -1))
    np.testing.assert_allclose(table[["tongue tip", "tongue body", "lower lip", "upper lip"]].to_numpy(), expected,
                               atol=1e-6)


def test_without_recordings_a_config_names_them(pos_project, tmp_path, capsys):
    folder, paths = pos_project
    model_path = tmp_path / "plain.json"
    assert main(["fit", "--config", str(folder / "config.yaml"), "--degree", "1", "-o", str(model_path)]) == 0
    # A plain model with the config's n_components (the guide set's length).
    assert len(json.loads(model_path.read_text())["components"]) == 4
    config = str(folder / "config.yaml")
    assert main(["encode", str(model_path), "--config", config, "-o", str(tmp_path / "p.csv")]) == 0
    assert read_table(tmp_path / "p.csv")["recording"].unique().tolist() == ["0021", "0022"]
    err = usage_error(["fit", "-o", str(model_path)], capsys)
    assert "give the recording files (or --config with corpus.recordings)" in err


def test_a_config_that_cuts_takes_into_utterances_encodes_each_utterance(pos_project, tmp_path, capsys):
    folder, paths = pos_project
    project = tmp_path / "project"
    (project / "tables").mkdir(parents=True)
    (project / "tables" / "words.csv").write_text(
        "recording,utterance,start_s,end_s\n0021,001,0.0,1.0\n0021,002,1.0,2.0\n0022,001,0.5,1.5\n"
    )
    config = project / "config.yaml"
    recordings = ", ".join(f'"{p}"' for p in paths)
    config.write_text(
        POS_CONFIG.replace('["pos/*.pos"]', f"[{recordings}]").replace(
            "  format: pos\n", "  format: pos\n  segments: {intervals: tables/words.csv}\n"
        )
    )
    model_path = tmp_path / "m.json"
    assert main(["fit", "--config", str(config), "--degree", "1", "--components", "2", "-o", str(model_path)]) == 0
    assert main(["encode", str(model_path), "--config", str(config), "-o", str(tmp_path / "p.csv")]) == 0
    table = read_table(tmp_path / "p.csv")
    # The intervals table is found beside the config; utterances are named {stem}-{utterance}.
    sizes = table.groupby("recording", sort=False).size().to_dict()
    assert sizes == {"0021-001": 250, "0021-002": 250, "0022-001": 250}


def test_config_problems_are_data_errors_naming_the_file_and_key(pos_project, tmp_path, capsys):
    folder, paths = pos_project
    bad = tmp_path / "bad.yaml"
    bad.write_text(POS_CONFIG.replace("method: none", "method: rigid"))
    err = data_error(["fit", *paths, "--config", str(bad), "-o", str(tmp_path / "m.json")], capsys)
    assert re.search(r"bad.yaml: config alignment.method: 'rigid'", err)
    err = data_error(["fit", *paths, "--config", str(tmp_path / "none.yaml"), "-o", str(tmp_path / "m.json")], capsys)
    assert "none.yaml: no such config file" in err
    (tmp_path / "list.yaml").write_text("- corpus\n")
    err = data_error(["fit", *paths, "--config", str(tmp_path / "list.yaml"), "-o", str(tmp_path / "m.json")], capsys)
    assert "list.yaml: a config is a mapping of sections" in err
    err = data_error(["fit", "--config", str(folder / "config.yaml"), "--guide-set", "paper",
                      "-o", str(tmp_path / "m.json")], capsys)
    assert "config.yaml: has no guide set 'paper' (guide sets are: tongue-and-lips)" in err


def test_guide_set_alone_needs_a_file_to_pick_from(session, tmp_path, capsys):
    folder, paths, _ = session
    err = usage_error(["fit", *paths, "--guide-set", "jaw", "-o", str(tmp_path / "m.json")], capsys)
    assert "--guide-set needs --guides FILE or --config FILE" in err


def test_a_frames_file_takes_no_reader_flags(session, tmp_path, capsys):
    folder, paths, _ = session
    frames = tmp_path / "frames.npz"
    recordings = read_session(paths[:2])
    cleaned = clean_session(recordings, max_gap=10)
    cleaned_frames = Frames(
        coords=cleaned.coords, markers=cleaned.markers, utterance=cleaned.utterance, frame=cleaned.frame
    )
    cleaned_frames.save(frames)
    err = usage_error(["fit", str(frames), "--format", "c3d", "-o", str(tmp_path / "m.json")], capsys)
    assert "--format, --option, --options and --axes read recordings; a frames file is read as it is" in err
    assert main(["fit", str(frames), "--degree", "1", "--components", "2", "-o", str(tmp_path / "m.json")]) == 0
    document = json.loads((tmp_path / "m.json").read_text())
    assert document["markers"] == cleaned.markers and document.get("alignment") is None
    # An aligned frames file: the model keeps how new recordings are aligned.
    aligned = align_frames(
        cleaned.coords, cleaned.markers, cleaned.utterance, cleaned.frame, method="umeyama", reference_markers=REFERENCE
    )
    cleaned_frames.aligned(
        aligned["aligned"], method="umeyama", reference_markers=REFERENCE, reference_shape=aligned["target"],
        weights={}, residual_mm=aligned["residual"],
    ).save(frames)
    assert main(["fit", str(frames), "--degree", "1", "--components", "2", "-o", str(tmp_path / "m.json")]) == 0
    alignment = json.loads((tmp_path / "m.json").read_text())["alignment"]
    assert alignment["method"] == "umeyama" and alignment["reference_markers"] == REFERENCE


# ------------------------------------------------------------------ decode's frame rate


@pytest.fixture
def plain_model(session, tmp_path):
    folder, paths, _ = session
    path = tmp_path / "plain.json"
    assert main(["fit", *paths[:3], "--degree", "1", "--components", "2", "-o", str(path)]) == 0
    return path


def test_decode_takes_the_rate_from_time_s_within_each_recording(plain_model, session, tmp_path, capsys):
    folder, paths, _ = session
    assert main(["encode", str(plain_model), *paths[:2], "-o", str(tmp_path / "p.csv")]) == 0
    # time_s starts again at 0 in the second recording; the steps within each give 100 Hz.
    assert main(["decode", str(plain_model), str(tmp_path / "p.csv"), "-o", str(tmp_path / "d.trc")]) == 0
    assert read_recording(tmp_path / "d.trc").rate_hz == pytest.approx(100.0)
    assert "at 100 Hz" in capsys.readouterr().out
    table = pd.read_csv(tmp_path / "p.csv")
    table["time_s"] *= 2
    table.to_csv(tmp_path / "slow.csv", index=False)
    assert main(["decode", str(plain_model), str(tmp_path / "slow.csv"), "-o", str(tmp_path / "d.trc")]) == 0
    assert read_recording(tmp_path / "d.trc").rate_hz == pytest.approx(50.0)
    # --rate wins.
    assert main(["decode", str(plain_model), str(tmp_path / "slow.csv"), "--rate", "250",
                 "-o", str(tmp_path / "d.c3d")]) == 0
    assert read_recording(tmp_path / "d.c3d").rate_hz == pytest.approx(250.0)


def test_decode_without_a_rate_is_a_usage_error_naming_the_remedy(plain_model, tmp_path, capsys):
    first = Model.load(plain_model).component_names_[0]
    (tmp_path / "p.csv").write_text(f"recording,{first}\nsweep,0.5\nsweep,-0.5\n")
    err = usage_error(["decode", str(plain_model), str(tmp_path / "p.csv"), "-o", str(tmp_path / "d.c3d")], capsys)
    assert re.search(r"gnome decode: error: the frame rate is unknown: .*p.csv has no time_s column; "
                     r"give it with --rate HZ", err)
    (tmp_path / "t.csv").write_text(f"time_s,{first}\n0.0,0.5\n0.0,-0.5\n")
    err = usage_error(["decode", str(plain_model), str(tmp_path / "t.csv"), "-o", str(tmp_path / "d.c3d")], capsys)
    assert "t.csv has a time_s column that is not increasing numbers within each recording; give it with --rate" in err
    (tmp_path / "one.csv").write_text(f"time_s,{first}\n0.0,0.5\n")
    err = usage_error(["decode", str(plain_model), str(tmp_path / "one.csv"), "-o", str(tmp_path / "d.c3d")], capsys)
    assert "one.csv has too few rows in time_s for a step" in err
    assert not (tmp_path / "d.c3d").exists()
    err = usage_error(["decode", str(plain_model), str(tmp_path / "p.csv"), "--rate", "0",
                       "-o", str(tmp_path / "d.c3d")], capsys)
    assert "--rate must be a positive number of frames per second, got 0" in err
    err = usage_error(["decode", str(plain_model), str(tmp_path / "p.csv"), "--rate", "100",
                       "-o", str(tmp_path / "d.bvh")], capsys)
    assert "d.bvh: give a .c3d or .trc file name" in err
    assert main(["decode", str(plain_model), str(tmp_path / "p.csv"), "--rate", "100",
                 "-o", str(tmp_path / "d.c3d")]) == 0


# ------------------------------------------------------------------ help


def test_help_shows_an_example_and_the_exit_status(capsys):
    for command in ("init", "fit", "encode", "decode"):
        with pytest.raises(SystemExit) as stopped:
            main([command, "--help"])
        assert stopped.value.code == 0
        out = capsys.readouterr().out
        assert "example:" in out and EXIT_CODES in out
    assert EXIT_CODES in build_parser().format_help()
    assert "1  data error" in EXIT_CODES and "2  usage error" in EXIT_CODES


def test_an_unknown_command_or_flag_is_a_usage_error(capsys):
    usage_error(["fitt"], capsys)
    err = usage_error(["decode", "m.json", "p.csv", "-o", "d.c3d", "--fps", "100"], capsys)
    assert "unrecognized arguments: --fps 100" in err
