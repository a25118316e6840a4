"""Reading a session as utterances: one per file, or cut by segments or by a table of intervals."""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from gnome.io import write_trc
from gnome.recording import Recording
from gnome.reading import read_session

HASKINS = Path(__file__).resolve().parents[3] / "shared" / "data" / "haskins-ieee-ema"


def long_take(path):
    rng = np.random.default_rng(0)
    coords = np.cumsum(rng.normal(scale=0.2, size=(300, 3, 3)), axis=0) + 100.0
    write_trc(path, Recording(coords, ["A", "B", "C"], 100.0))
    return coords


def test_one_utterance_per_file(tmp_path):
    long_take(tmp_path / "take1.trc")
    long_take(tmp_path / "take2.trc")
    session = read_session([tmp_path / "take1.trc", tmp_path / "take2.trc"])
    assert list(session) == ["take1", "take2"]


def test_a_long_take_is_cut_by_a_table_of_intervals(tmp_path):
    coords = long_take(tmp_path / "take.trc")
    pd.DataFrame(
        {"recording": ["take", "take"], "utterance": ["ada", "idi"], "start_s": [0.5, 1.5], "end_s": [1.0, 2.5]}
    ).to_csv(tmp_path / "intervals.csv", index=False)
    session = read_session([tmp_path / "take.trc"], segments={"intervals": str(tmp_path / "intervals.csv")})
    assert list(session) == ["take-ada", "take-idi"]
    # [start, end): frames 50..99 and 150..249 at 100 Hz.
    np.testing.assert_allclose(session["take-ada"].coords, coords[50:100], atol=1e-4)
    assert session["take-idi"].coords.shape[0] == 100


def test_intervals_that_name_nothing_are_refused(tmp_path):
    long_take(tmp_path / "take.trc")
    pd.DataFrame({"recording": ["other"], "utterance": ["x"], "start_s": [0.0], "end_s": [1.0]}).to_csv(
        tmp_path / "intervals.csv", index=False
    )
    with pytest.raises(ValueError, match=r"take.trc: no interval to cut it by"):
        read_session([tmp_path / "take.trc"], segments={"intervals": str(tmp_path / "intervals.csv")})
    with pytest.raises(ValueError, match=r"no such file"):
        read_session([tmp_path / "take.trc"], segments={"intervals": str(tmp_path / "missing.csv")})


@pytest.mark.skipif(not HASKINS.is_dir(), reason=f"the Haskins EMA sample recordings are not at {HASKINS}")
def test_a_recording_is_cut_by_its_own_word_segments():
    path = HASKINS / "F01_B01_S01_R01_N.mat"
    session = read_session([path], format="mview", segments={"tier": "word", "labels": ["BIRCH", "CANOE"]})
    names = list(session)
    assert [n.split("-", 1)[1] for n in names] == ["BIRCH", "CANOE"]
    assert all(r.coords.shape[1] == 8 and 5 < r.coords.shape[0] < 100 for r in session.values())
