"""The guide designer in a real browser: headless Chromium, driven through chromedriver.

The page is built from the aligned frames of the reduced simulated corpus. The study's guide set
(config.yaml's ``paper``) is rebuilt by real clicks on the markers of the face, the axis boxes,
the name field and Accept, and the page's components, scores and measures are compared with
``gnome.Model`` fitted on the same guide set, to 1e-9. The exported YAML, pasted into the
config, gives that model again. Without Chromium, chromedriver or selenium the tests are skipped,
with the reason; with CI=true they fail instead.
"""

from __future__ import annotations

import io
import json
from pathlib import Path

import numpy as np
import pytest
import yaml

from gnome import Model
from gnome.model import guide_columns
from test_explorer import CONFIG, REDUCED, browser_errors, driver  # noqa: F401 (the module's Chromium)

pytestmark = pytest.mark.browser

#: The page's numbers must agree with the library's to this (mm, mm of score, or shares).
TOLERANCE = 1e-9
PAPER = CONFIG["guide_sets"]["paper"]
N_DIMS = 3


@pytest.fixture(scope="module")
def session(tmp_path_factory):
    """The reduced corpus's aligned frames and designer pages: the session's, one above the size
    limit, and one whose markers and components have hostile names."""
    from gnome.align import align_heads
    from gnome.clean import clean_session
    from gnome.designer import build_designer
    from gnome.files import write_text
    from gnome.frames import Frames
    from gnome.io import read_c3d
    from gnome.synth import simulate_corpus, write_corpus

    folder = tmp_path_factory.mktemp("designer")
    corpus = simulate_corpus(**{**CONFIG["simulation"], **REDUCED})
    paths = write_corpus(corpus, folder / "recordings", folder / "truth.csv")
    recordings = {path.stem: read_c3d(path) for path in paths}
    reference = CONFIG["alignment"]["reference_markers"]
    cleaned = clean_session(recordings, max_gap=CONFIG["cleaning"]["max_gap_frames"], keep_markers=reference)
    aligned, _, _ = align_heads(cleaned.coords, cleaned.markers, reference, reference="mean")
    frames = Frames(coords=aligned, markers=cleaned.markers, utterance=cleaned.utterance, frame=cleaned.frame)
    pages = {"session": folder / "index.html", "limited": folder / "limited.html", "hostile": folder / "hostile.html"}
    write_text(build_designer(frames, guide_sets=CONFIG["guide_sets"]), pages["session"])
    write_text(build_designer(frames, guide_sets=CONFIG["guide_sets"], max_values=aligned[:, :, 0].size), pages["limited"])
    renamed = {name: HOSTILE_MARKERS.get(name, name) for name in cleaned.markers}
    hostile_set = [
        {**c, "name": HOSTILE_COMPONENTS.get(k, c["name"]), "markers": [renamed[m] for m in c["markers"]]}
        for k, c in enumerate(PAPER[:3])
    ]
    hostile_frames = Frames(
        coords=aligned, markers=[renamed[m] for m in cleaned.markers], utterance=cleaned.utterance, frame=cleaned.frame
    )
    write_text(build_designer(hostile_frames, guide_sets={"hostile": hostile_set}), pages["hostile"])
    midsagittal = Frames(coords=aligned[:, :, 1:], markers=cleaned.markers, utterance=cleaned.utterance, frame=cleaned.frame)
    pages["midsagittal"] = folder / "midsagittal.html"
    write_text(build_designer(midsagittal, guide_sets={"midsagittal": MIDSAGITTAL_SET}, degree=1), pages["midsagittal"])
    markers = list(cleaned.markers)
    return {"folder": folder, "pages": pages, "coords": aligned, "markers": markers, "hostile_set": hostile_set}


#: A guide set for 2-D (anterior, vertical) data: no lateral axis.
MIDSAGITTAL_SET = [
    {"name": "jaw open/close", "markers": ["CHN", "RCHN", "LCHN"]},
    {"name": "lip protrusion", "markers": ["ULC", "LLC"], "axes": "y"},
    {"name": "lip open/close", "markers": ["ULC", "LLC"], "axes": "z"},
]


HOSTILE_MARKERS = {"CHN": "</script><img src=x onerror=window.__pwned=1>", "RMC": "R&amp;M\"C'\u2028"}
HOSTILE_COMPONENTS = {0: "<svg onload=window.__pwned=2>", 1: 'lips "&" \\ \U0001F600'}


def fit_library(session, guide_set, degree, n_components=None):
    """``gnome.Model`` on the session's frames with the guide set's columns, as the workflow fits it."""
    components = guide_set[: n_components or len(guide_set)]
    guides = [guide_columns(session["markers"], c["markers"], c.get("axes"), n_dims=N_DIMS) for c in components]
    X = session["coords"].reshape(len(session["coords"]), -1)
    return Model(len(guides), degree=degree, guides=guides, component_names=[c["name"] for c in components]).fit(X)


def open_page(driver, session, name="session"):  # noqa: F811
    driver.get(session["pages"][name].as_uri())
    assert driver.execute_script("return typeof window.gnomeDesigner") == "object"
    if not state(driver)["limited"]:
        driver.execute_script("window.gnomeDesigner.pause()")


def state(driver):  # noqa: F811
    return driver.execute_script("return window.gnomeDesigner.state()")


def click_marker(driver, name, markers):  # noqa: F811
    """Click the hollow circle of marker ``name`` on the canvas where it stands clearest of the others."""
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By

    index = markers.index(name)
    best = None
    for panel in driver.execute_script("return window.gnomeDesigner.layout()"):
        points = np.array(panel["points"])
        clearance = np.delete(np.hypot(*(points - points[index]).T), index).min()
        if best is None or clearance > best[0]:
            best = (clearance, panel)
    clearance, panel = best
    assert clearance > 3, (name, clearance)  # px: a click lands nearer this marker than any other
    canvas = driver.find_element(By.ID, panel["id"])
    x, y = panel["points"][index]
    dx = panel["border"] + x - canvas.size["width"] / 2
    dy = panel["border"] + y - canvas.size["height"] / 2
    ActionChains(driver).move_to_element_with_offset(canvas, int(round(dx)), int(round(dy))).click().perform()


def design_by_clicks(driver, session, components):  # noqa: F811
    """Form each component's guide by clicks, name it and accept it; returns the states before each Accept."""
    from selenium.webdriver.common.by import By

    before = []
    for k, component in enumerate(components):
        for marker in component["markers"]:
            click_marker(driver, marker, session["markers"])
        wanted = component.get("axes") or "xyz"
        for letter in "xyz":
            box = driver.find_element(By.ID, f"axis-{letter}")
            if box.is_selected() != (letter in wanted):
                box.click()
        name = driver.find_element(By.ID, "component-name")
        name.clear()
        name.send_keys(component["name"])
        driver.execute_script("window.gnomeDesigner.setPhase(1)")
        current = state(driver)
        assert current["step"] == k and current["guide"]["markers"] == component["markers"], current["guide"]
        assert current["guide"]["axes"] == wanted and current["guide"]["name"] == component["name"]
        before.append(current)
        driver.find_element(By.ID, "accept").click()
    return before


def assert_component_like(page, model, k):
    np.testing.assert_allclose(page["direction"], model.directions_[k], rtol=0, atol=TOLERANCE)
    np.testing.assert_allclose(page["coefficients"], model.coefficients_[k], rtol=0, atol=TOLERANCE)
    for key in ("score_mean", "score_std", "score_min", "score_max"):
        assert page[key] == pytest.approx(getattr(model, key + "_")[k], abs=TOLERANCE), key
    assert page["columns"] == model.guide_columns_[k].tolist()
    return max(
        np.abs(np.subtract(page["direction"], model.directions_[k])).max(),
        np.abs(np.subtract(page["coefficients"], model.coefficients_[k])).max(),
    )


def assert_measures_like(rows, model, session, pca=None):
    """The page's measures after 1..k components against gnome.evaluate.model_metrics of the model."""
    from gnome.evaluate import model_metrics

    metrics = model_metrics(model, session["coords"], name="library")
    for row, (_, expected) in zip(rows, metrics.iterrows()):
        for key in ("component_variance", "relative_variance", "variance_explained", "mean_marker_error_mm"):
            assert row[key] == pytest.approx(expected[key], abs=TOLERANCE), (row, key)
    if pca is not None:
        plain = model_metrics(Model(len(rows), degree=1).fit(session["coords"].reshape(len(session["coords"]), -1)),
                              session["coords"], name="plain")
        for row, (_, expected) in zip(pca, plain.iterrows()):
            for key in ("variance_explained", "mean_marker_error_mm"):
                assert row[key] == pytest.approx(expected[key], abs=TOLERANCE), (row, key)


def test_the_page_opens_on_the_plain_component_of_the_data(driver, session):  # noqa: F811
    from selenium.webdriver.common.by import By

    open_page(driver, session)
    current = state(driver)
    assert current["step"] == 0 and current["candidate"] is None and current["degree"] == 3
    assert {c.get_attribute("id") for c in driver.find_elements(By.TAG_NAME, "canvas")} == {
        "view-plain-frontal", "view-plain-profile", "view-guided-frontal", "view-guided-profile",
    }
    # The plain first component at degree 3 is the plain cubic model's first component.
    X = session["coords"].reshape(len(session["coords"]), -1)
    plain = Model(1, degree=3).fit(X)
    assert_component_like(current["plain"], plain, 0)
    assert current["plain"]["variance_explained"] == pytest.approx(plain.variance_explained_[0], abs=TOLERANCE)
    shown = driver.find_element(By.ID, "measures-plain").text
    assert shown.startswith(f"Explains {100 * plain.variance_explained_[0]:.2f} % of the remaining variance"), shown
    # Animated from the minimum to the maximum score: at phase 1 the face is the model's at score_max.
    driver.execute_script("window.gnomeDesigner.setPhase(1)")
    drawn = np.array(state(driver)["drawn"]["plain"])
    np.testing.assert_allclose(drawn.ravel(), plain.inverse_transform([[plain.score_max_[0]]])[0], rtol=0, atol=TOLERANCE)
    assert browser_errors(driver) == []


def test_clicks_rebuild_the_study_guide_set_with_the_library_numbers(driver, session):  # noqa: F811
    from selenium.webdriver.common.by import By

    open_page(driver, session)
    before = design_by_clicks(driver, session, PAPER)
    model = fit_library(session, PAPER, degree=3)
    current = state(driver)
    assert current["step"] == 6 and [a["guide"]["name"] for a in current["accepted"]] == [c["name"] for c in PAPER]
    largest = max(assert_component_like(page, model, k) for k, page in enumerate(current["accepted"]))
    # Each step's candidate, before Accept, was that component; and fitted well under a second.
    for k, step in enumerate(before):
        assert_component_like(step["candidate"], model, k)
        assert step["candidate"]["milliseconds"] < 1000 and step["plain"]["milliseconds"] < 1000
    # Scores: the page's training scores are Model.transform's.
    X = session["coords"].reshape(len(session["coords"]), -1)
    expected = model.transform(X)
    scores = np.array([driver.execute_script("return window.gnomeDesigner.scores(arguments[0])", k) for k in range(6)]).T
    np.testing.assert_allclose(scores, expected, rtol=0, atol=TOLERANCE)
    largest = max(largest, np.abs(scores - expected).max())
    # Measures of the design and of plain PCA, as the table shows them.
    table = current["table"]
    assert [row["k"] for row in table] == [1, 2, 3, 4, 5, 6] and not any(row["candidate"] for row in table)
    assert_measures_like([row["measures"] for row in table], model, session, pca=[row["pca"] for row in table])
    cells = [td.text for td in driver.find_elements(By.CSS_SELECTOR, "#design-rows tr:last-child td")]
    assert cells[1] == PAPER[5]["name"] and cells[2] == "CHN, RCHN, LCHN (x)"
    assert cells[5] == f"{100 * model.variance_explained_[5]:.2f} %"
    # The plain component of the sixth step is that of a model whose sixth guide is every column.
    all_columns = [{"name": "all", "markers": session["markers"]}]
    with_plain = fit_library(session, PAPER[:5] + all_columns, degree=3)
    assert_component_like(before[5]["plain"], with_plain, 5)
    # Animated from its minimum to its maximum: at phase 1 the face is the model's at that score,
    # every earlier score zero.
    for k, step in enumerate(before):
        at_max = np.zeros((1, k + 1))
        at_max[0, k] = model.score_max_[k]
        drawn = np.array(step["drawn"]["guided"]).ravel()
        np.testing.assert_allclose(drawn, model.inverse_transform(at_max)[0], rtol=0, atol=TOLERANCE)
    print(f"largest difference page vs library: {largest:.3g}")
    assert browser_errors(driver) == []


def replay(driver, name, *, all_steps=True, names=tuple(CONFIG["guide_sets"])):  # noqa: F811
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support.ui import Select

    names = list(names)
    Select(driver.find_element(By.ID, "guide-set")).select_by_value(str(names.index(name)))
    driver.find_element(By.ID, "replay-all" if all_steps else "replay").click()
    return state(driver)


def untimed(components):
    """Components without the time their fit took: what must repeat exactly."""
    return [{key: value for key, value in c.items() if key != "milliseconds"} for c in components]


def test_replay_undo_and_a_change_of_degree_keep_the_library_numbers(driver, session):  # noqa: F811
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support.ui import Select

    open_page(driver, session)
    # Step by step: the first guide of the set is selected, its component fitted, Accept takes it.
    stepwise = replay(driver, "paper", all_steps=False)
    assert stepwise["replaying"] == "paper" and stepwise["step"] == 0
    assert stepwise["guide"] == {"name": PAPER[0]["name"], "markers": PAPER[0]["markers"], "axes": "xyz"}
    driver.find_element(By.ID, "accept").click()
    second = state(driver)
    assert second["step"] == 1 and second["guide"]["name"] == PAPER[1]["name"]
    chips = [chip.text for chip in driver.find_elements(By.CSS_SELECTOR, "#selected button")]
    assert chips == [f"{m} \u00d7" for m in PAPER[1]["markers"]]
    # The picture of docs/designer.png: step 3, two components accepted, the third's guide selected.
    driver.find_element(By.ID, "accept").click()
    driver.execute_script("window.gnomeDesigner.setPhase(0.9); window.scrollTo(0, 0)")
    # Chromium's screenshot of the whole page, not only the window's height.
    size = {"width": 1400, "height": 860, "deviceScaleFactor": 1, "mobile": False}
    driver.execute_cdp_cmd("Emulation.setDeviceMetricsOverride", size)
    try:
        screenshot = driver.get_screenshot_as_png()
    finally:
        driver.execute_cdp_cmd("Emulation.clearDeviceMetricsOverride", {})
    (session["folder"] / "designer.png").write_bytes(screenshot)
    from PIL import Image

    shot = np.asarray(Image.open(io.BytesIO(screenshot)).convert("L"))
    assert shot.var() > 0 and len(np.unique(shot)) > 3
    assert len(driver.find_elements(By.CSS_SELECTOR, "#design-rows tr")) == 3  # two accepted, one candidate
    # The whole set at once, as clicks give it.
    done = replay(driver, "paper")
    model = fit_library(session, PAPER, degree=3)
    assert done["step"] == 6 and done["queue"] == [] and done["replaying"] is None
    for k, page in enumerate(done["accepted"]):
        assert_component_like(page, model, k)
    # Undo: the last step goes, its guide is selected again; accepting it gives the same numbers.
    driver.find_element(By.ID, "undo").click()
    undone = state(driver)
    assert undone["step"] == 5 and untimed(undone["accepted"]) == untimed(done["accepted"][:5])
    assert undone["guide"]["name"] == PAPER[5]["name"] and undone["guide"]["axes"] == "x"
    driver.find_element(By.ID, "accept").click()
    assert untimed(state(driver)["accepted"]) == untimed(done["accepted"])
    # Linear: every accepted step refitted at degree 1, as Model(degree=1).
    Select(driver.find_element(By.ID, "degree")).select_by_value("1")
    linear = state(driver)
    model = fit_library(session, PAPER, degree=1)
    assert linear["degree"] == 1 and linear["step"] == 6
    for k, page in enumerate(linear["accepted"]):
        assert_component_like(page, model, k)
    assert_measures_like(linear["accepted"], model, session)
    assert browser_errors(driver) == []


def paste_into_config(exported):
    """config.yaml with the exported block pasted below its "guide_sets:" line and the model line
    it suggests uncommented below "models:"."""
    lines = (Path(__file__).resolve().parents[2] / "config.yaml").read_text().splitlines()
    model_line = next(line for line in exported.splitlines() if line.startswith("  #   "))
    at = lines.index("guide_sets:")
    lines[at + 1 : at + 1] = exported.rstrip("\n").splitlines()
    at = lines.index("models:")
    lines.insert(at + 1, "  " + model_line[len("  #   ") :])
    return "\n".join(lines) + "\n"


def test_the_exported_guide_set_pasted_into_the_config_gives_the_page_model(driver, session):  # noqa: F811
    from selenium.webdriver.common.by import By

    from gnome.config import load_config

    open_page(driver, session)
    chosen = CONFIG["guide_sets"]["jaw-midsagittal"]
    designed = replay(driver, "jaw-midsagittal")
    name = driver.find_element(By.ID, "set-name")
    name.clear()
    name.send_keys("mine")
    driver.find_element(By.ID, "export-yaml").click()
    exported = driver.find_element(By.ID, "export").get_attribute("value")
    assert "  mine:\n" in exported and '      axes: "yz"\n' in exported
    assert "  #   mine-cubic: {degree: 3, guide_set: mine}" in exported
    config = load_config(yaml.safe_load(paste_into_config(exported)), check_files=False)
    assert config["models"]["mine-cubic"] == {"degree": 3, "guide_set": "mine"}
    pasted = config["guide_sets"]["mine"]
    assert [c["name"] for c in pasted] == [c["name"] for c in chosen]
    assert [(c["markers"], c.get("axes")) for c in pasted] == [(c["markers"], c.get("axes")) for c in chosen]
    model = fit_library(session, pasted, degree=config["models"]["mine-cubic"]["degree"])
    for k, page in enumerate(designed["accepted"]):
        assert_component_like(page, model, k)
    assert_measures_like(designed["accepted"], model, session)
    # The session record: each step's plain component, the guide chosen, what it explained.
    driver.find_element(By.ID, "export-session").click()
    record = json.loads(driver.find_element(By.ID, "export").get_attribute("value"))
    assert (record["format"], record["version"], record["guide_set"], record["degree"]) == ("gnome-designer-session", 1, "mine", 3)
    assert record["n_frames"] == len(session["coords"]) and record["markers"] == session["markers"]
    assert [s["guide"]["name"] for s in record["steps"]] == [c["name"] for c in chosen]
    assert record["steps"][0]["guide"] == {"name": chosen[0]["name"], "markers": chosen[0]["markers"], "axes": "yz"}
    for step, page in zip(record["steps"], designed["accepted"]):
        assert step["explained"]["variance_explained"] == page["variance_explained"]
        assert 0 < step["plain"]["relative_variance"] <= 1 and len(step["plain"]["moves_most"]) == 5
    assert record["steps"][0]["plain"]["relative_variance"] >= record["steps"][0]["explained"]["relative_variance"]
    link = driver.find_element(By.ID, "download")
    assert link.get_attribute("download") == "mine-session.json" and link.get_attribute("href").startswith("blob:")
    # A name a config would refuse is refused here.
    name.clear()
    name.send_keys("my set")
    driver.find_element(By.ID, "export-yaml").click()
    assert state(driver)["error"] and "must be letters, digits" in state(driver)["message"]
    assert browser_errors(driver) == []


def test_above_the_size_limit_the_page_shows_the_python_api_instead(driver, session):  # noqa: F811
    from selenium.webdriver.common.by import By

    open_page(driver, session, "limited")
    assert state(driver) == {"limited": True, "step": 0}
    assert not driver.find_element(By.ID, "designer").is_displayed()
    limit = driver.find_element(By.ID, "limit")
    assert limit.is_displayed()
    assert "too large to design in the browser" in limit.text and "gnome.Model with guides=" in limit.text
    assert "model = Model(len(guides), degree=3, guides=guides," in limit.text
    assert browser_errors(driver) == []


def test_hostile_names_are_shown_as_text_and_exported_exactly(driver, session):  # noqa: F811
    from selenium.webdriver.common.by import By

    open_page(driver, session, "hostile")
    driver.find_element(By.ID, "replay").click()
    chips = [chip.text for chip in driver.find_elements(By.CSS_SELECTOR, "#selected button")]
    assert chips == [f"{m} \u00d7" for m in session["hostile_set"][0]["markers"]]
    driver.find_element(By.ID, "replay-all").click()
    cells = [td.text for td in driver.find_elements(By.CSS_SELECTOR, "#design-rows td.text")]
    assert cells[0] == HOSTILE_COMPONENTS[0] and cells[2] == HOSTILE_COMPONENTS[1]
    # A marker chosen by name from the list: its option and its button show the name as text.
    from selenium.webdriver.support.ui import Select

    names = [HOSTILE_MARKERS.get(m, m) for m in session["markers"]]
    position = names.index(HOSTILE_MARKERS["RMC"])
    options = driver.execute_script("return [...document.querySelectorAll('#add-marker option')].map(o => o.textContent)")
    assert options[1:] == names
    Select(driver.find_element(By.ID, "add-marker")).select_by_value(str(position))
    assert state(driver)["guide"]["markers"] == [HOSTILE_MARKERS["RMC"]]
    driver.find_element(By.ID, "export-yaml").click()
    exported = driver.find_element(By.ID, "export").get_attribute("value")
    assert exported.isascii()
    pasted = yaml.safe_load("guide_sets:\n" + exported)["guide_sets"]["designed"]
    assert pasted == session["hostile_set"]
    assert driver.execute_script("return typeof window.__pwned") == "undefined"
    assert browser_errors(driver) == []


def test_two_dimensional_data_are_designed_in_one_midsagittal_panel(driver, session):  # noqa: F811
    from selenium.webdriver.common.by import By

    open_page(driver, session, "midsagittal")
    assert {c.get_attribute("id") for c in driver.find_elements(By.TAG_NAME, "canvas")} == {
        "view-plain-midsagittal", "view-guided-midsagittal",
    }
    assert [box.get_attribute("id") for box in driver.find_elements(By.CSS_SELECTOR, "#axes input")] == ["axis-y", "axis-z"]
    done = replay(driver, "midsagittal", names=["midsagittal"])
    coords = session["coords"][:, :, 1:]
    guides = [guide_columns(session["markers"], c["markers"], c.get("axes"), n_dims=2) for c in MIDSAGITTAL_SET]
    model = Model(3, degree=1, guides=guides).fit(coords.reshape(len(coords), -1))
    assert done["degree"] == 1 and done["step"] == 3
    for k, page in enumerate(done["accepted"]):
        assert_component_like(page, model, k)
    assert_measures_like(done["accepted"], model, {"coords": coords})
    assert browser_errors(driver) == []
