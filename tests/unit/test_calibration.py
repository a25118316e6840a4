"""Tests of gnome.calibration: the calibrated speaker against the paper's Figure 6."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
import yaml

from gnome import calibration
from gnome.calibration import PAPER_RELATIVE_VARIANCE, TOLERANCE, calibration_table, main

CONFIG = yaml.safe_load((Path(__file__).resolve().parents[2] / "config.yaml").read_text(encoding="utf-8"))

#: Plain PCA's shares on the easy speaker (the values the issue reports, %): far from the paper.
EASY_SHARES = np.array([71.6, 76.0, 53.3, 36.7, 33.4, 44.7]) / 100


@pytest.fixture(scope="module")
def calibrated():
    return calibration_table(CONFIG, speaker="calibrated")


def test_the_calibrated_speaker_has_the_papers_shape(calibrated):
    table = calibrated
    assert table["component"].tolist() == [1, 2, 3, 4, 5, 6]
    assert table["target"].tolist() == [0.60, 0.60, 0.34, 0.25, 0.25, 0.25]
    for row in table.itertuples():
        assert abs(row.reached - row.target) <= TOLERANCE, (row.component, row.reached, row.target)
    assert table["within"].all()
    # six components then leave what the paper's shares imply: 1 - 0.4 * 0.4 * 0.66 * 0.75**3 = 95.5 %
    left = np.prod(1 - table["reached"].to_numpy())
    assert 1 - left == pytest.approx(0.955, abs=0.015)


def test_a_share_outside_the_tolerance_is_reported(monkeypatch, capsys):
    monkeypatch.setattr(calibration, "study_relative_variance", lambda config, speaker=None: EASY_SHARES)
    table = calibration_table(CONFIG, speaker="easy")
    assert not table["within"].any()
    np.testing.assert_allclose(table["difference"], EASY_SHARES - np.array(PAPER_RELATIVE_VARIANCE))
    assert main(["--config", str(Path(__file__).resolve().parents[2] / "config.yaml"), "--speaker", "easy"]) == 1
    printed = capsys.readouterr().out.splitlines()
    assert printed[0] == "| component | target (%) | reached (%) | difference (points) |"
    assert printed[2] == "| 1 | 60 | 71.6 | +11.6 |" and printed[-1] == "| 6 | 25 | 44.7 | +19.7 |"


def test_shares_within_the_tolerance_pass(monkeypatch):
    shares = np.array(PAPER_RELATIVE_VARIANCE) + np.array([0.05, -0.05, 0.0, 0.049, -0.01, 0.0])
    monkeypatch.setattr(calibration, "study_relative_variance", lambda config, speaker=None: shares)
    assert calibration_table(CONFIG)["within"].all()


def test_fewer_than_six_components_are_refused(monkeypatch):
    monkeypatch.setattr(calibration, "study_relative_variance", lambda config, speaker=None: EASY_SHARES[:4])
    message = "n_components: the calibration needs at least 6 components, the config fits 4"
    with pytest.raises(ValueError, match=re.escape(message)):
        calibration_table(CONFIG)


def test_bad_arguments_are_refused():
    with pytest.raises(ValueError, match=re.escape("speaker must be one of calibrated, easy, got 'hard'")):
        calibration.study_relative_variance(CONFIG, speaker="hard")
    with pytest.raises(TypeError, match="config must be a mapping as read from YAML, got str"):
        calibration.study_relative_variance("config.yaml")


def test_the_readme_shows_the_calibration_this_code_reaches(calibrated):
    readme = (Path(__file__).resolve().parents[2] / "README.md").read_text(encoding="utf-8")
    shown = re.search(r"<!-- calibration:start -->\n(.*?)\n<!-- calibration:end -->", readme, re.S)
    assert shown, "README.md has no calibration block"
    rows = {line.split("|")[1].strip(): line.split("|")[2:-1] for line in shown.group(1).splitlines()[2:]}
    target = [float(cell) for cell in rows["the paper's Figure 6 (target)"]]
    reached = [float(cell) for cell in rows["the simulated speaker"]]
    assert target == [round(100 * value) for value in calibrated["target"]]
    assert reached == [round(100 * value, 1) for value in calibrated["reached"]]
