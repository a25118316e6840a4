"""The session record the guide designer exports, read back by the audit's reader.

The page replays the study's guide set (and the guide set of hostile names) in headless
Chromium, exports its session record, and :func:`gnome.design_record.read_design_record` reads
it: every step, with the library's numbers, and no problem against the frames it came from.
"""

from __future__ import annotations

import numpy as np
import pytest

from gnome.design_record import design_steps, read_design_record, record_problems
from test_designer import PAPER, fit_library, open_page, replay, session  # noqa: F401 (the module's pages)
from test_explorer import browser_errors, driver  # noqa: F401 (the module's Chromium)

pytestmark = pytest.mark.browser


def export(driver, folder, name):  # noqa: F811
    text = driver.execute_script("return window.gnomeDesigner.exportSession()")
    path = folder / f"{name}-session.json"
    path.write_text(text, encoding="utf-8")
    return read_design_record(path)


def test_the_exported_session_record_reads_back_with_the_library_numbers(driver, session, tmp_path):  # noqa: F811
    open_page(driver, session)
    replay(driver, "paper")
    record = export(driver, tmp_path, "paper")
    assert [(s.guide_name, list(s.markers)) for s in record.steps] == [(c["name"], c["markers"]) for c in PAPER]
    assert (record.n_frames, record.n_dims, list(record.markers), record.degree) == (
        len(session["coords"]), 3, session["markers"], 3)
    model = fit_library(session, PAPER, degree=3)
    table = design_steps(record)
    explained = np.asarray(model.variance_explained_)
    np.testing.assert_allclose(table["variance_explained"], explained, rtol=0, atol=1e-9)
    before = np.concatenate([[0.0], explained[:-1]])
    np.testing.assert_allclose(table["guided_share"], (explained - before) / (1 - before), rtol=0, atol=1e-9)
    assert table["plain_share"].between(0, 1).all()
    assert record_problems(record, session["markers"], n_dims=3, n_frames=len(session["coords"])) == []
    assert record_problems(record, session["markers"][1:], n_dims=3) != []
    assert browser_errors(driver) == []


def test_a_session_record_of_hostile_names_reads_back_exactly(driver, session, tmp_path):  # noqa: F811
    open_page(driver, session, "hostile")
    replay(driver, "hostile", names=("hostile",))
    record = export(driver, tmp_path, "hostile")
    assert [(s.guide_name, list(s.markers)) for s in record.steps] == [
        (c["name"], c["markers"]) for c in session["hostile_set"]]
    assert browser_errors(driver) == []
