"""The explorer page in a real browser: headless Chromium, driven through chromedriver.

A page is built from models fitted on a reduced simulated corpus; the tests move its sliders
and play an utterance with real input events, and compare the positions the page draws with
``Model.inverse_transform`` to 1e-9 mm. Without Chromium, chromedriver or selenium the tests
are skipped, with the reason; with CI=true they fail instead.
"""

from __future__ import annotations

import io
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from gnome import Model
from samples import unavailable

pytestmark = pytest.mark.browser

REPO = Path(__file__).resolve().parents[2]
CONFIG = yaml.safe_load((REPO / "config.yaml").read_text())
REDUCED = {
    "vowels": ["a", "i"],
    "consonants": ["d", "p", "l", "sh"],
    "reliable_vowels": ["a", "i"],
    "reliable_consonants": ["d", "p", "l", "sh"],
}
#: The page's decoder must agree with Python's to this, in mm.
TOLERANCE_MM = 1e-9
#: The colour the page draws markers in (#0072B2), and how far antialiasing may move it.
MARKER_RGB = np.array([0x00, 0x72, 0xB2])
COLOUR_TOLERANCE = 40
#: Chromium's switches: headless, and none of its own connections (they hang on a closed network).
CHROMIUM_ARGUMENTS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--window-size=1400,900",
]


def missing_requirements():
    missing = []
    try:
        import selenium  # noqa: F401
    except ImportError:
        missing.append("the Python package selenium (pip install -e '.[test]')")
    if not (shutil.which("chromium") or shutil.which("chromium-browser")):
        missing.append("a chromium executable on PATH (Debian: apt-get install chromium)")
    if not shutil.which("chromedriver"):
        missing.append("chromedriver on PATH (Debian: apt-get install chromium-driver)")
    return missing


@pytest.fixture(scope="module")
def driver():
    missing = missing_requirements()
    if missing:
        unavailable("the browser test needs " + ", ".join(missing))
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    profile = tempfile.mkdtemp(prefix="gnome-chromium-")
    options = webdriver.ChromeOptions()
    options.binary_location = shutil.which("chromium") or shutil.which("chromium-browser")
    for argument in [*CHROMIUM_ARGUMENTS, f"--user-data-dir={profile}"]:
        options.add_argument(argument)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    # An explicit driver path: Selenium Manager is never asked to find or download one.
    browser = webdriver.Chrome(service=Service(shutil.which("chromedriver")), options=options)
    browser.set_script_timeout(30)
    yield browser
    browser.quit()
    shutil.rmtree(profile, ignore_errors=True)


@pytest.fixture(scope="module")
def pages(tmp_path_factory):
    """Explorer pages of a guided cubic model (3-D) and a plain cubic one (2-D, y-z plane)."""
    from gnome.align import align_heads
    from gnome.clean import clean_session
    from gnome.explorer import build_explorer
    from gnome.files import write_text
    from gnome.frames import Frames
    from gnome.io import read_c3d
    from gnome.specs import fit_study_model
    from gnome.synth import simulate_corpus, write_corpus

    folder = tmp_path_factory.mktemp("explorer")
    corpus = simulate_corpus(**{**CONFIG["simulation"], **REDUCED})
    paths = write_corpus(corpus, folder / "recordings", folder / "truth.csv")
    recordings = {path.stem: read_c3d(path) for path in paths}
    reference = CONFIG["alignment"]["reference_markers"]
    session = clean_session(recordings, max_gap=CONFIG["cleaning"]["max_gap_frames"], keep_markers=reference)
    aligned, _, _ = align_heads(session.coords, session.markers, reference, reference="mean")
    built = {}
    for name, coords, degree, guide_set in [
        ("guided-cubic", aligned, 3, CONFIG["guide_sets"]["paper"]),
        ("midsagittal", aligned[:, :, 1:], 3, None),
    ]:
        model, axes = fit_study_model(
            coords, session.markers, degree=degree, n_components=CONFIG["n_components"], guide_set=guide_set
        )
        n_dims = coords.shape[2]
        model_path = folder / f"{name}.json"
        model.save(model_path, markers=session.markers, n_dims=n_dims, guide_axes=axes, extra={"model": name})
        frames = Frames(
            coords=coords,
            markers=session.markers,
            utterance=session.utterance,
            frame=session.frame,
            rate_hz=session.rate_hz,
        )
        page = folder / f"{name}.html"
        write_text(build_explorer(model_path, frames), page)
        built[name] = {"page": page, "model": Model.load(model_path), "frames": frames, "n_dims": n_dims}
    return built


def open_page(driver, page):
    driver.get(page["page"].as_uri())
    assert driver.execute_script("return typeof window.gnomeExplorer") == "object"
    return page


def state(driver):
    """Scores, drawn positions, utterance and frame, read in one script (so consistent)."""
    return driver.execute_script("return window.gnomeExplorer.state()")


def assert_drawn_like_python(model, current, n_dims):
    scores = np.array([current["scores"]], dtype=np.float64)
    drawn = np.array(current["positions"], dtype=np.float64)
    expected = model.inverse_transform(scores)[0].reshape(-1, n_dims)
    assert drawn.shape == expected.shape
    np.testing.assert_allclose(drawn, expected, rtol=0, atol=TOLERANCE_MM)


def browser_errors(driver):
    return [entry for entry in driver.get_log("browser") if entry["level"] == "SEVERE"]


def slider_click(driver, component, fraction):
    """Click on slider ``component`` at ``fraction`` of its width (a real pointer event)."""
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By

    slider = driver.find_element(By.ID, f"score-{component}")
    offset = int(round((fraction - 0.5) * slider.size["width"]))
    ActionChains(driver).move_to_element_with_offset(slider, offset, 0).click().perform()
    return slider


def test_the_page_opens_without_errors_at_the_neutral_face(driver, pages):
    from selenium.webdriver.common.by import By

    page = open_page(driver, pages["guided-cubic"])
    model = page["model"]
    current = state(driver)
    assert current["scores"] == [0] * len(model.directions_)
    assert current["playing"] is False and current["utterance"] is None
    assert_drawn_like_python(model, current, 3)
    labels = [driver.find_element(By.CSS_SELECTOR, f'label[for="score-{k}"]').text for k in range(6)]
    assert labels == [c["name"] for c in CONFIG["guide_sets"]["paper"][:6]]
    variance = np.diff(model.variance_explained_, prepend=0.0)
    for k in range(6):
        shown = driver.find_element(By.ID, f"variance-{k}").text
        assert shown.startswith(f"{100 * variance[k]:.2f} % of the variance"), shown
    assert {c.get_attribute("id") for c in driver.find_elements(By.TAG_NAME, "canvas")} == {
        "view-frontal",
        "view-profile",
    }
    assert browser_errors(driver) == []


def test_moving_a_slider_draws_the_positions_python_decodes(driver, pages):
    from selenium.webdriver.common.by import By
    from selenium.webdriver.common.keys import Keys

    page = open_page(driver, pages["guided-cubic"])
    model = page["model"]
    neutral = np.array(state(driver)["positions"])
    # A click at 80 % of the jaw slider: the first score moves towards its maximum, alone.
    slider_click(driver, 0, 0.8)
    moved = state(driver)
    low, high = model.score_min_[0], model.score_max_[0]
    assert low + 0.6 * (high - low) < moved["scores"][0] < low + 0.95 * (high - low)
    assert moved["scores"][1:] == [0] * 5
    assert_drawn_like_python(model, moved, 3)
    assert np.abs(np.array(moved["positions"]) - neutral).max() > 1.0  # mm: the jaw opened
    assert driver.find_element(By.ID, "value-0").text == f"{moved['scores'][0]:.2f}"
    # Arrow keys on the lip slider move that score and keep the jaw's.
    driver.find_element(By.ID, "score-1").send_keys(Keys.ARROW_LEFT, Keys.ARROW_LEFT)
    keyed = state(driver)
    assert keyed["scores"][0] == moved["scores"][0] and keyed["scores"][1] < 0
    assert_drawn_like_python(model, keyed, 3)
    # "Neutral" puts every score back to zero.
    driver.find_element(By.ID, "reset").click()
    reset = state(driver)
    assert reset["scores"] == [0] * 6
    np.testing.assert_array_equal(reset["positions"], neutral)
    assert browser_errors(driver) == []


def test_the_decoder_continues_linearly_beyond_the_training_range_as_python_does(driver, pages):
    page = open_page(driver, pages["guided-cubic"])
    model = page["model"]
    rng = np.random.default_rng(6)
    span = model.score_max_ - model.score_min_
    # Inside the range, and up to one range beyond either end, where the powers >= 2 are held.
    scores = rng.uniform(model.score_min_ - span, model.score_max_ + span, size=(40, 6))
    scores[0] = model.score_max_ + span
    scores[1] = model.score_min_
    decoded = np.array(
        driver.execute_script("return arguments[0].map(s => window.gnomeExplorer.decode(s))", scores.tolist())
    )
    np.testing.assert_allclose(decoded.reshape(40, -1), model.inverse_transform(scores), rtol=0, atol=TOLERANCE_MM)
    # Extrapolated as a cubic, without holding the powers, the face would be far from this.
    z = (scores[:1] - model.score_mean_) / model.score_std_
    unheld = model.mean_ + sum(np.vander(z[:, k], 4, increasing=True) @ model.coefficients_[k] for k in range(6))
    assert np.abs(unheld - decoded[0].reshape(1, -1)).max() > 1.0  # mm
    # setScores draws what it is given, beyond the range too.
    driver.execute_script("window.gnomeExplorer.setScores(arguments[0])", scores[0].tolist())
    assert_drawn_like_python(model, state(driver), 3)


def expected_trajectory(page, utterance):
    """``Model.transform`` of an utterance's aligned frames, in the order of their frame numbers."""
    frames = page["frames"]
    rows = np.flatnonzero(frames.utterance == utterance)
    rows = rows[np.argsort(frames.frame[rows], kind="stable")]
    return frames.frame[rows], page["model"].transform(frames.coords[rows].reshape(rows.size, -1))


def test_play_animates_the_encoded_trajectory_of_the_chosen_utterance(driver, pages):
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support.ui import Select

    page = open_page(driver, pages["guided-cubic"])
    model = page["model"]
    names = driver.execute_script("return window.gnomeExplorer.utterances()")
    assert names == list(dict.fromkeys(page["frames"].utterance.tolist()))
    utterance = names[1]
    Select(driver.find_element(By.ID, "utterance")).select_by_index(1)
    numbers, trajectory = expected_trajectory(page, utterance)
    chosen = state(driver)
    assert (chosen["utterance"], chosen["frame"], chosen["playing"]) == (utterance, 0, False)
    np.testing.assert_array_equal(chosen["scores"], trajectory[0])
    driver.find_element(By.ID, "play").click()
    seen = []
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        seen.append(state(driver))
        if not seen[-1]["playing"]:
            break
        time.sleep(0.1)
    playing = [s for s in seen if s["playing"]]
    frames = [s["frame"] for s in playing]
    assert len(set(frames)) >= 3, frames
    assert frames == sorted(frames)
    last = seen[-1]
    assert not last["playing"] and last["frame"] == len(trajectory) - 1
    for current in [*playing, last]:
        assert current["utterance"] == utterance
        assert current["frameNumber"] == numbers[current["frame"]]
        # The page plays Python's encoded scores exactly, and draws what Python decodes from them.
        np.testing.assert_array_equal(current["scores"], trajectory[current["frame"]])
        assert_drawn_like_python(model, current, 3)
    first, final = np.array(playing[0]["positions"]), np.array(last["positions"])
    assert np.abs(final - first).max() > 0.1  # mm: the face moved along the utterance
    assert browser_errors(driver) == []


def canvas_pixels(driver, panel):
    from PIL import Image
    from selenium.webdriver.common.by import By

    canvas = driver.find_element(By.ID, f"view-{panel}")
    image = Image.open(io.BytesIO(canvas.screenshot_as_png)).convert("RGB")
    return np.asarray(image).astype(int)


def marker_pixels(driver, panel):
    """Where each marker should be drawn in the screenshot of a panel: pixel row and column."""
    return np.array(
        driver.execute_script(
            """
            const canvas = document.getElementById('view-' + arguments[0]);
            const view = JSON.parse(document.getElementById('gnome-view').textContent);
            const panel = view.panels.find(p => p.id === arguments[0]);
            const [h, v] = panel.axes;
            const b = view.bounds, up = b.length - 1;
            const scale = canvas.clientHeight / (b[up][1] - b[up][0]);
            const border = canvas.clientLeft, ratio = window.devicePixelRatio;
            return window.gnomeExplorer.positions().map(p => [
                (border + canvas.clientHeight - (p[v] - b[v][0]) * scale) * ratio,
                (border + (p[h] - b[h][0]) * scale) * ratio]);
            """,
            panel,
        )
    )


def assert_markers_drawn_where_decoded(driver, panel):
    pixels = canvas_pixels(driver, panel)
    for row, column in np.rint(marker_pixels(driver, panel)).astype(int):
        patch = pixels[max(row - 1, 0) : row + 2, max(column - 1, 0) : column + 2]
        distance = np.abs(patch - MARKER_RGB).max(axis=2).min()
        assert distance <= COLOUR_TOLERANCE, (panel, row, column, patch.tolist())
    return pixels


def test_the_screenshot_shows_the_mesh_where_the_positions_are(driver, pages):
    from PIL import Image

    page = open_page(driver, pages["guided-cubic"])
    model = page["model"]
    shot = np.asarray(Image.open(io.BytesIO(driver.get_screenshot_as_png())).convert("L"))
    assert shot.var() > 0 and len(np.unique(shot)) > 3
    before = {panel: assert_markers_drawn_where_decoded(driver, panel) for panel in ("frontal", "profile")}
    scores = np.zeros(6)
    scores[0] = model.score_max_[0]
    driver.execute_script("window.gnomeExplorer.setScores(arguments[0])", scores.tolist())
    for panel in ("frontal", "profile"):
        after = assert_markers_drawn_where_decoded(driver, panel)
        assert after.shape == before[panel].shape
        assert (after != before[panel]).any(axis=2).mean() > 0.001, panel


def test_a_two_dimensional_model_is_drawn_in_one_midsagittal_panel(driver, pages):
    from selenium.webdriver.common.by import By

    page = open_page(driver, pages["midsagittal"])
    model = page["model"]
    assert [c.get_attribute("id") for c in driver.find_elements(By.TAG_NAME, "canvas")] == ["view-midsagittal"]
    slider_click(driver, 1, 0.15)
    moved = state(driver)
    low, high = model.score_min_[1], model.score_max_[1]
    assert low + 0.05 * (high - low) < moved["scores"][1] < low + 0.3 * (high - low)
    assert moved["scores"][0] == 0 and np.array(moved["positions"]).shape == (model.n_vars_ // 2, 2)
    assert_drawn_like_python(model, moved, 2)
    assert_markers_drawn_where_decoded(driver, "midsagittal")
    assert browser_errors(driver) == []
