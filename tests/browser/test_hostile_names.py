"""Marker, guide and utterance names full of HTML and script syntax, end to end, in a browser.

The reduced simulated corpus is written as a lab's C3D files with hostile marker names (head
reference and guide markers among them) and a hostile file stem, the study's config names
them and gives the guide components hostile names, and the README's command runs it with the
report. Every page the run made (the explorer pages, the audit, Snakemake's report with each
category and result opened) is then loaded in headless Chromium: none of the payloads, which
would each set ``window.__pwned``, may run, and no alert may open. Names that would break out of
the ``<script>`` elements of Snakemake's report are refused at start instead, with the message
naming the key and the sequence.
"""

from __future__ import annotations

import dataclasses
import json
import time

import pytest
import yaml
from named_session import renamed_truth, simulated_takes, snakemake, study_config, write_takes

from test_explorer import driver  # noqa: F401 (the module's Chromium)

pytestmark = [pytest.mark.browser, pytest.mark.slow]

#: Marker renames: head reference markers, guide markers and others. No spaces: the recordings
#: table lists a recording's markers separated by spaces.
MARKERS = {
    "RTMP": "<img/src=x/onerror=window.__pwned=1>",
    "FHC": '"><svg/onload=window.__pwned=2>',
    "CHN": "'><script>window.__pwned=3;//",
    "RMC": "R&amp;M&C'\"",
    "LMC": "<!-comment-><b>LMC",
    "SUB1": "*SUB1*_[x](javascript:window.__pwned=4)",
}
#: The guide components' names in the config.
COMPONENTS = {
    0: "<img src=y onerror=window.__pwned=5>",
    1: "lips \"&\" <svg onload=window.__pwned=6>",
}
#: A file stem, so an utterance name, of the same kind.
STEM = "<svg onload=window.__pwned=7>"


def rename(name):
    return MARKERS.get(name, name)


def hostile_config(directory):
    config = study_config(
        corpus={"simulate": False, "recordings": ["c3d/*.c3d"], "truth": "truth.csv"},
        validation={"scheme": "k-fold", "k": 3, "seed": 0, "bootstrap": 10},
    )
    config["alignment"]["reference_markers"] = [rename(m) for m in config["alignment"]["reference_markers"]]
    config["guide_sets"] = {"paper": config["guide_sets"]["paper"]}
    for k, component in enumerate(config["guide_sets"]["paper"]):
        component["markers"] = [rename(m) for m in component["markers"]]
        component["name"] = COMPONENTS.get(k, component["name"])
    config["guide_candidates"] = {
        name: {**candidate, "markers": [rename(m) for m in candidate["markers"]]}
        for name, candidate in config.get("guide_candidates", {}).items()
    }
    if not config["guide_candidates"]:
        del config["guide_candidates"]
    config["sweep"] = {"guide_sets": [], "degrees": [], "alignments": []}
    # Three components hold both hostile component names; fewer animations to make.
    config["n_components"] = 3
    config["claims"]["components"] = 3
    config["figures"]["extreme_components"] = 2
    config["figures"] = {k: v for k, v in config.get("figures", {}).items() if k != "mesh_triangles"}
    return config


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    directory = tmp_path_factory.mktemp("hostile")
    recordings, truth = simulated_takes()
    first = next(u for u in recordings if "-t-" not in u)
    stems = {u: (STEM if u == first else u) for u in recordings}
    renamed = [dataclasses.replace(r, markers=[rename(m) for m in r.markers]) for r in recordings.values()]
    write_takes(directory, [stems[u] for u in recordings], renamed)
    renamed_truth(truth, stems).to_csv(directory / "truth.csv", index=False, float_format="%.6f")
    (directory / "config.yaml").write_text(yaml.safe_dump(hostile_config(directory), sort_keys=False))
    done = snakemake(directory, "--report-after-run", "--report", "results/report.html")
    assert done.returncode == 0, done.stderr[-5000:]
    return directory


def pages(directory):
    found = sorted((directory / "results/explorer").glob("*.html"))
    found += [directory / "results/audit/audit.html", directory / "results/report.html"]
    assert all(page.is_file() for page in found), found
    return found


def assert_nothing_ran(driver):
    from selenium.common.exceptions import NoAlertPresentException

    assert driver.execute_script("return typeof window.__pwned") == "undefined"
    with pytest.raises(NoAlertPresentException):
        driver.switch_to.alert.text  # noqa: B018 (raises when no alert is open)


def test_the_names_reach_the_outputs(run):
    selection = (run / "results/clean/selection.csv").read_text()
    for name in (*MARKERS.values(), STEM):
        assert name.replace('"', '""') in selection, name
    model = json.loads((run / "results/models/guided-cubic.json").read_text())
    assert [c["name"] for c in model["components"][:2]] == [COMPONENTS[0], COMPONENTS[1]]


def test_no_page_runs_a_script_it_did_not_ship(run, driver):  # noqa: F811
    opened = []
    for page in pages(run):
        driver.get(page.as_uri())
        time.sleep(0.5)
        assert_nothing_ran(driver)
        opened.append(page.name)
        if page.name == "report.html":
            # Open every category and every result, so each caption and table is rendered.
            categories = driver.execute_script("return Object.keys(categories)")
            results = driver.execute_script("return Object.keys(results)")
            assert categories and results
            for category in categories:
                driver.execute_script("app.showCategory(arguments[0])", category)
                assert_nothing_ran(driver)
            for result in results:
                driver.execute_script("app.showResultInfo(arguments[0])", result)
                time.sleep(0.05)
                assert_nothing_ran(driver)
            caption = driver.execute_script(
                "const key = Object.keys(results).find(k => k.includes('alignment_residual'));"
                "return results[key].caption"
            )
            assert "&lt;img/src=x/onerror=window.__pwned=1&gt;" in caption
    assert "audit.html" in opened and "guided-cubic.html" in opened


def test_the_explorer_shows_the_names_as_text(run, driver):  # noqa: F811
    from selenium.webdriver.common.by import By

    driver.get((run / "results/explorer/guided-cubic.html").as_uri())
    labels = [driver.find_element(By.CSS_SELECTOR, f'label[for="score-{k}"]').text for k in range(2)]
    assert labels == [COMPONENTS[0], COMPONENTS[1]]
    assert STEM in driver.execute_script("return window.gnomeExplorer.utterances()")
    assert_nothing_ran(driver)


def test_the_audit_shows_the_reference_markers_as_text(run, driver):  # noqa: F811
    driver.get((run / "results/audit/audit.html").as_uri())
    text = driver.execute_script("return document.body.innerText")
    assert f"Head reference markers: {MARKERS['RTMP']}, LTMP, {MARKERS['FHC']}, NSR." in text
    assert_nothing_ran(driver)


def test_a_name_that_would_break_out_of_the_report_is_refused_at_start(tmp_path):
    recordings, _ = simulated_takes()
    write_takes(tmp_path, list(recordings)[:2], list(recordings.values())[:2])
    config = study_config(corpus={"simulate": False, "recordings": ["c3d/*.c3d"]})
    config["guide_sets"]["paper"][0]["name"] = "jaw</script><script>window.__pwned=8//"
    (tmp_path / "config.yaml").write_text(yaml.safe_dump(config, sort_keys=False))
    done = snakemake(tmp_path, "-n")
    assert done.returncode != 0
    assert (
        "config guide_sets.paper[0].name: 'jaw</script><script>window.__pwned=8//' holds '</', which would break "
        "out of the <script> element that Snakemake's report embeds rule parameters in, unescaped"
    ) in done.stderr + done.stdout
