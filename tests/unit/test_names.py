"""Names are strings: utterance, marker, recording and model names that look like numbers, missing
values or booleans come back from every table the workflow writes exactly as they were written."""

import numpy as np
import pandas as pd
import pytest

from gnome.audit import marker_cleaning, worst_utterances
from gnome.evaluate import match_truth
from gnome.figures.quality import plot_availability
from gnome.files import read_table, read_triangles, write_csv
from gnome.frames import Frames
from gnome.io import write_trc
from gnome.mesh import mesh_triangles
from gnome.recording import Recording
from gnome.reading import read_session

# Stems as Carstens software writes them, leading zeros, and strings pandas would otherwise read
# as a float, a missing value, a boolean or a negative number.
NAMES = ["0021", "0022", "007", "1e3", "nan", "NA", "true", "-1"]


def test_name_columns_round_trip_through_write_csv(tmp_path):
    table = pd.DataFrame(
        {
            "utterance": NAMES,
            "marker": NAMES[::-1],
            "frame": np.arange(len(NAMES)),
            "rms_mm": [0.25, np.nan, 1.0, 2.5, 3.0, np.nan, 0.5, 1e-3],
            "flagged": [True, False] * 4,
        }
    )
    write_csv(table, tmp_path / "t.csv")
    back = read_table(tmp_path / "t.csv")
    assert back["utterance"].tolist() == NAMES
    assert back["marker"].tolist() == NAMES[::-1]
    # The other columns are read as before: numbers, booleans, empty cells as missing.
    assert back["frame"].dtype == np.int64 and back["flagged"].dtype == bool
    np.testing.assert_array_equal(back["rms_mm"].to_numpy(), table["rms_mm"].to_numpy())
    # What plain pandas makes of the same file: the reason for read_table.
    plain = pd.read_csv(tmp_path / "t.csv")
    assert plain["utterance"].isna().sum() == 2  # "nan" and "NA"
    write_csv(table[table["utterance"].isin(["0021", "0022", "007", "1e3", "-1"])], tmp_path / "numeric.csv")
    assert pd.read_csv(tmp_path / "numeric.csv")["utterance"].tolist() == [21.0, 22.0, 7.0, 1000.0, -1.0]
    assert read_table(tmp_path / "numeric.csv")["utterance"].tolist() == ["0021", "0022", "007", "1e3", "-1"]


def test_an_empty_name_stays_an_empty_string_not_a_missing_value(tmp_path):
    write_csv(pd.DataFrame({"kind": ["marker", "marker"], "name": ["TT", "NA"], "reason": ["", "too few"]}),
              tmp_path / "selection.csv")
    back = read_table(tmp_path / "selection.csv")
    assert back["name"].tolist() == ["TT", "NA"]
    assert back["reason"].tolist() == ["", "too few"]


def test_columns_named_by_the_caller_and_the_index_are_strings(tmp_path):
    write_csv(pd.DataFrame({"take": NAMES, "value": np.arange(8.0)}), tmp_path / "t.csv")
    assert read_table(tmp_path / "t.csv", names=["take"])["take"].tolist() == NAMES
    # Without naming it, a column is read as pandas reads it.
    assert read_table(tmp_path / "t.csv", names=())["take"].tolist() != NAMES
    indexed = read_table(tmp_path / "t.csv", names=(), index="take")
    assert indexed.index.tolist() == NAMES and indexed.index.name == "take"


def test_a_marker_table_keeps_its_utterance_index_and_marker_columns(tmp_path):
    """availability.csv, filled.csv, spikes.csv: a row per utterance, a column per marker."""
    availability = pd.DataFrame(
        np.linspace(0.5, 1.0, 64).reshape(8, 8), index=pd.Index(NAMES, name="utterance"), columns=NAMES
    )
    write_csv(availability, tmp_path / "availability.csv", index=True)
    back = read_table(tmp_path / "availability.csv", names=(), index="utterance")
    assert back.index.tolist() == NAMES
    assert back.columns.tolist() == NAMES and all(type(label) is str for label in back.columns)
    np.testing.assert_allclose(back.to_numpy(), availability.to_numpy(), rtol=1e-9)


def test_the_availability_figure_takes_numeric_stems(tmp_path):
    """The crash of a session of takes 0021.pos, 0022.pos: the utterances were read back as 21, 22."""
    availability = pd.DataFrame(
        [[1.0, 1.0, 0.5], [1.0, 0.9, 1.0], [1.0, 1.0, 1.0]],
        index=pd.Index(["0021", "0022", "nan"], name="utterance"),
        columns=["TT", "1e3", "NA"],
    )
    write_csv(availability, tmp_path / "availability.csv", index=True)
    selection = pd.DataFrame(
        {
            "kind": ["marker"] * 3 + ["utterance"] * 3,
            "name": ["TT", "1e3", "NA", "0021", "0022", "nan"],
            "kept": [True, False, True, True, True, False],
            "reason": ["", "incomplete", "", "", "", "incomplete"],
        }
    )
    write_csv(selection, tmp_path / "selection.csv")
    table = read_table(tmp_path / "availability.csv", names=(), index="utterance")
    chosen = read_table(tmp_path / "selection.csv")
    kept = chosen[chosen["kept"]]
    figure = plot_availability(
        table, kept[kept["kind"] == "marker"]["name"].tolist(), kept[kept["kind"] == "utterance"]["name"].tolist()
    )
    axes = figure.axes[0]
    assert [label.get_text() for label in axes.get_yticklabels()] == ["0021", "0022", "nan"]
    assert [label.get_text() for label in axes.get_xticklabels()] == ["TT", "1e3", "NA"]
    # Read as pandas reads it, the same file fails as the session did.
    with pytest.raises(ValueError, match=r"0021, 0022 not in the index"):
        plain = pd.read_csv(tmp_path / "availability.csv", index_col="utterance")
        plot_availability(plain, ["TT"], ["0021", "0022"])


def test_the_audit_tables_keep_marker_and_utterance_names(tmp_path):
    markers = ["1e3", "nan", "007"]
    tables = {}
    for name, values in (("availability", 1.0), ("filled", 2), ("spikes", 0)):
        table = pd.DataFrame(values, index=pd.Index(["0021", "NA"], name="utterance"), columns=markers)
        write_csv(table, tmp_path / f"{name}.csv", index=True)
        tables[name] = read_table(tmp_path / f"{name}.csv", names=["utterance"])
    write_csv(
        pd.DataFrame({"kind": ["marker"] * 3, "name": markers, "kept": [True, True, False], "reason": ["", "", "x"]}),
        tmp_path / "selection.csv",
    )
    cleaning = marker_cleaning(tables["availability"], tables["filled"], tables["spikes"],
                               read_table(tmp_path / "selection.csv"))
    assert cleaning.index.tolist() == markers
    assert cleaning["filled_samples"].tolist() == [4, 4, 4] and cleaning["kept"].tolist() == [True, True, False]
    write_csv(pd.DataFrame({"utterance": ["0021", "0021", "-1"], "frame": [0, 1, 0], "rms_mm": [0.1, 0.3, 0.5]}),
              tmp_path / "residual.csv")
    worst = worst_utterances(read_table(tmp_path / "residual.csv"))
    assert worst.index.tolist() == ["-1", "0021"]


def test_a_truth_table_matches_frames_of_numeric_utterances(tmp_path):
    utterance = np.array(["0021", "0021", "007", "true"])
    frame = np.array([0, 1, 0, 0])
    write_csv(pd.DataFrame({"utterance": utterance, "frame": frame, "jaw_open": [0.1, 0.2, 0.3, 0.4]}),
              tmp_path / "truth.csv")
    matched, articulators = match_truth(read_table(tmp_path / "truth.csv"), utterance, frame, source="truth.csv")
    assert articulators == ["jaw_open"]
    np.testing.assert_allclose(matched["jaw_open"], [0.1, 0.2, 0.3, 0.4])


def test_intervals_name_recordings_and_utterances_as_written(tmp_path):
    rng = np.random.default_rng(1)
    for stem in ("0021", "1e3"):
        coords = np.cumsum(rng.normal(scale=0.2, size=(200, 3, 3)), axis=0) + 100.0
        write_trc(tmp_path / f"{stem}.trc", Recording(coords, ["TT", "007", "nan"], 100.0))
    write_csv(
        pd.DataFrame(
            {
                "recording": ["0021", "0021", "1e3"],
                "utterance": ["007", "nan", "true"],
                "start_s": [0.0, 1.0, 0.5],
                "end_s": [1.0, 2.0, 1.5],
            }
        ),
        tmp_path / "intervals.csv",
    )
    session = read_session([tmp_path / "0021.trc", tmp_path / "1e3.trc"],
                           segments={"intervals": str(tmp_path / "intervals.csv")})
    assert list(session) == ["0021-007", "0021-nan", "1e3-true"]
    assert session["0021-nan"].markers == ["TT", "007", "nan"]


def test_the_frames_file_keeps_names_as_strings(tmp_path):
    coords = np.zeros((8, 3, 3))
    Frames(coords=coords, markers=["1e3", "nan", "0021"], utterance=NAMES, frame=np.arange(8)).save(
        tmp_path / "frames.npz"
    )
    frames = Frames.load(tmp_path / "frames.npz")
    assert frames.markers.tolist() == ["1e3", "nan", "0021"] and frames.utterance.tolist() == NAMES
    assert frames.utterance.dtype.kind == "U"


def test_read_table_names_the_file_when_it_cannot_read_it(tmp_path):
    with pytest.raises(FileNotFoundError, match=r"missing\.csv: no such file"):
        read_table(tmp_path / "missing.csv")
    (tmp_path / "empty.csv").write_text("")
    with pytest.raises(ValueError, match=r"empty\.csv: not a readable CSV table"):
        read_table(tmp_path / "empty.csv")
    write_csv(pd.DataFrame({"name": ["a"], "value": [1]}), tmp_path / "t.csv")
    with pytest.raises(ValueError, match=r"t\.csv: has no column 'utterance' to index by \(columns are: name, value\)"):
        read_table(tmp_path / "t.csv", index="utterance")


FACE_MARKERS = ["0021", "1e3", "nan", "UL", "LL"]
FACE = np.array([[0.0, 0.0, 0.0], [10.0, 0.0, 0.0], [5.0, 0.0, 8.0], [5.0, 0.0, -4.0], [5.0, 0.0, -9.0]])


@pytest.mark.parametrize(
    ("filename", "text"),
    [
        ("mesh.txt", "# upper lip\n0021 1e3 nan\n\n0021\tUL   1e3\n"),
        ("mesh.csv", "# upper lip\n0021,1e3,nan\n\n 0021, UL ,\"1e3\"\n"),
    ],
)
def test_a_triangle_file_gives_triangles_by_marker_names(tmp_path, filename, text):
    (tmp_path / filename).write_text(text)
    assert read_triangles(tmp_path / filename) == [["0021", "1e3", "nan"], ["0021", "UL", "1e3"]]
    indices = mesh_triangles(FACE_MARKERS, FACE, str(tmp_path / filename))
    np.testing.assert_array_equal(indices, [[0, 1, 2], [0, 3, 1]])
    # The same triangles as a list in config.
    np.testing.assert_array_equal(indices, mesh_triangles(FACE_MARKERS, FACE, read_triangles(tmp_path / filename)))


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("0021 1e3 nan\n0021 UL\n", r"mesh\.txt, line 2: a triangle names 3 markers, got '0021 UL'"),
        ("0021 1e3 nan LL\n", r"mesh\.txt, line 1: a triangle names 3 markers, got '0021 1e3 nan LL'"),
        ("# c\n0021 UL 0021\n", r"mesh\.txt, line 2: a triangle names 3 different markers, got \['0021', 'UL', '0021'\]"),
        ("0021 1e3 nan\n21 UL LL\n", r"mesh\.txt, line 2: marker '21' is not one of the model's markers "
                                     r"\(markers are: 0021, 1e3, nan, UL, LL\)"),
        ("# nothing\n\n", r"mesh\.txt: no triangle in the mesh triangle file"),
    ],
)
def test_a_bad_triangle_file_is_refused_naming_the_line(tmp_path, text, message):
    (tmp_path / "mesh.txt").write_text(text)
    with pytest.raises(ValueError, match=message):
        mesh_triangles(FACE_MARKERS, FACE, tmp_path / "mesh.txt")


def test_a_missing_or_binary_triangle_file_is_refused(tmp_path):
    with pytest.raises(ValueError, match=r"absent\.txt: no such mesh triangle file"):
        read_triangles(tmp_path / "absent.txt")
    (tmp_path / "mesh.txt").write_bytes(b"\xff\xfe\x00")
    with pytest.raises(ValueError, match=r"mesh\.txt: not a UTF-8 text file"):
        read_triangles(tmp_path / "mesh.txt")
    with pytest.raises(ValueError, match=r"a triangle names 3 markers, got '0021'"):
        (tmp_path / "one.csv").write_text("0021\n")
        read_triangles(tmp_path / "one.csv")
