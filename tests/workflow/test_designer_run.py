"""The guide designer page the workflow itself builds, driven by clicks in headless Chromium.

tests/browser/test_designer.py tests the page builder on frames made in the test; here the page
is the one the README's command wrote (the trimmed study shared by the workflow tests,
results/designer/index.html), and the study's guide set (config.yaml's ``paper``) is rebuilt
on it by clicks. Its components, scores and measures must equal ``gnome.Model`` fitted on the
run's own aligned frames, to 1e-9. Needs chromium, chromedriver and selenium (skipped without
them, unless CI=true).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

# The browser tests' Chromium fixture and click helpers live beside them.
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "browser"))

from gnome.frames import Frames  # noqa: E402
from test_designer import (  # noqa: E402
    PAPER,
    TOLERANCE,
    assert_component_like,
    assert_measures_like,
    design_by_clicks,
    fit_library,
    open_page,
    state,
)
from test_explorer import browser_errors, driver  # noqa: E402,F401 (the module's Chromium)

pytestmark = [pytest.mark.slow, pytest.mark.browser]


@pytest.fixture(scope="module")
def run_session(trimmed_study):
    directory, _ = trimmed_study
    frames = Frames.load(directory / "results" / "aligned" / "frames.npz")
    return {
        "pages": {"session": directory / "results" / "designer" / "index.html"},
        "coords": frames.coords,
        "markers": frames.markers.tolist(),
    }


def test_the_default_runs_page_rebuilds_the_study_guide_set_with_the_library_numbers(driver, run_session):  # noqa: F811
    open_page(driver, run_session)
    assert state(driver)["step"] == 0
    design_by_clicks(driver, run_session, PAPER)
    model = fit_library(run_session, PAPER, degree=3)
    current = state(driver)
    assert [a["guide"]["name"] for a in current["accepted"]] == [c["name"] for c in PAPER]
    for k, page in enumerate(current["accepted"]):
        assert_component_like(page, model, k)
    X = run_session["coords"].reshape(len(run_session["coords"]), -1)
    scores = np.array(
        [driver.execute_script("return window.gnomeDesigner.scores(arguments[0])", k) for k in range(len(PAPER))]
    ).T
    np.testing.assert_allclose(scores, model.transform(X), rtol=0, atol=TOLERANCE)
    table = current["table"]
    assert_measures_like([row["measures"] for row in table], model, run_session, pca=[row["pca"] for row in table])
    assert browser_errors(driver) == []
