"""The guide designer's session record: read for the audit, refused when it is not one, shown escaped."""

from __future__ import annotations

import copy
import json
import math
import re
import time
from pathlib import Path
from types import SimpleNamespace

import nbformat
import numpy as np
import pandas as pd
import pytest
import yaml
from test_escaping import HOSTILE, Elements, assert_no_injected_markup

from gnome import audit
from gnome.config import ConfigError, load_config, load_schema
from gnome.design_record import (
    MAX_RECORD_BYTES,
    STEP_COLUMNS,
    DesignRecordError,
    design_steps,
    parse_design_record,
    read_design_record,
    record_problems,
)

REPO = Path(__file__).resolve().parents[2]
STUDY = yaml.safe_load((REPO / "config.yaml").read_text())
MARKERS = ["TT", "TB", "TD", "UL", "LL", "JAW"]


def measures(component_variance, relative_variance, variance_explained, error_mm):
    """The page's measures(component), designer_engine.js."""
    return {
        "component_variance": component_variance,
        "relative_variance": relative_variance,
        "variance_explained": variance_explained,
        "mean_marker_error_mm": error_mm,
    }


def page_record(markers=MARKERS, guides=(("jaw", ["JAW"], "yz"), ("lips", ["UL", "LL"], "xyz")), *, n_dims=3):
    """A record as designer.js's sessionRecord() builds it, field by field, in its order."""
    steps = []
    explained = 0.0
    for k, (name, guide_markers, axes) in enumerate(guides):
        share = 0.6 / (k + 1)
        before = explained
        explained += (1 - before) * share
        steps.append({
            "step": k + 1,
            "plain": {**measures(0.7 * (1 - before), 0.7, before + 0.7 * (1 - before), 1.5 - k * 0.2),
                      "moves_most": [f"{m} {2.5 - 0.1 * i:.1f} mm" for i, m in enumerate(markers[:5])]},
            "guide": {"name": name, "markers": list(guide_markers), "axes": axes},
            "explained": measures((1 - before) * share, share, explained, 1.6 - k * 0.2),
            "plain_pca": {"variance_explained": min(1.0, explained + 0.05), "mean_marker_error_mm": 1.4 - k * 0.2},
        })
    return {
        "format": "gnome-designer-session",
        "version": 1,
        "n_frames": 400,
        "n_dims": n_dims,
        "markers": list(markers),
        "degree": 3,
        "guide_set": "designed",
        "replayed_from": None,
        "total_variance": 12.25,
        "steps": steps,
    }


def save(record, path):
    """As the page's exportSession() writes it: JSON.stringify(record, null, 2) and a newline."""
    text = record if isinstance(record, str) else json.dumps(record, indent=2, ensure_ascii=False) + "\n"
    path.write_text(text, encoding="utf-8")
    return path


# ----------------------------------------------------------------------------- reading


def test_a_record_the_page_exports_reads_back_with_every_step(tmp_path):
    path = save(page_record(), tmp_path / "designed-session.json")
    record = read_design_record(path)
    assert (record.n_frames, record.n_dims, record.markers, record.degree) == (400, 3, tuple(MARKERS), 3)
    assert (record.guide_set, record.replayed_from, record.total_variance) == ("designed", None, 12.25)
    assert [(s.step, s.guide_name, s.markers, s.axes) for s in record.steps] == [
        (1, "jaw", ("JAW",), "yz"), (2, "lips", ("UL", "LL"), "xyz")]
    assert record.steps[0].moves_most[0] == "TT 2.5 mm"
    table = design_steps(record)
    assert list(table.columns) == list(STEP_COLUMNS)
    assert table["guide"].tolist() == ["jaw", "lips"]
    assert table["markers"].tolist() == ["JAW", "UL, LL"]
    assert table["degree"].tolist() == [3, 3]
    np.testing.assert_allclose(table["plain_share"], [0.7, 0.7], rtol=0, atol=1e-15)
    np.testing.assert_allclose(table["guided_share"], [0.6, 0.3], rtol=0, atol=1e-15)
    np.testing.assert_allclose(table["variance_explained"], [0.6, 0.6 + 0.4 * 0.3], rtol=0, atol=1e-15)


def test_a_step_without_a_plain_component_and_a_record_of_no_steps_are_read(tmp_path):
    record = page_record()
    record["steps"][1]["plain"] = None
    record["steps"][1]["plain_pca"] = None
    table = design_steps(read_design_record(save(record, tmp_path / "r.json")))
    assert math.isnan(table["plain_share"][1]) and math.isnan(table["plain_pca_variance_explained"][1])
    empty = page_record(guides=())
    assert design_steps(read_design_record(save(empty, tmp_path / "e.json"))).shape == (0, len(STEP_COLUMNS))


def test_a_cut_off_file_is_refused_with_its_name(tmp_path):
    text = json.dumps(page_record(), indent=2)
    path = save(text[: len(text) // 2], tmp_path / "cut.json")
    expected = rf"design record {re.escape(str(path))}: not JSON \(line \d+, column \d+"
    with pytest.raises(DesignRecordError, match=expected):
        read_design_record(path)


def test_a_deeply_nested_file_is_refused_before_it_is_parsed(tmp_path):
    record = page_record()
    record["steps"][0]["plain"]["moves_most"] = [[[[["x"]]]]]
    with pytest.raises(DesignRecordError, match=r"deep\.json: nested deeper than 8 lists and objects"):
        read_design_record(save(record, tmp_path / "deep.json"))
    # Far deeper than Python's parser could recurse: still one clear error, no RecursionError.
    with pytest.raises(DesignRecordError, match=r"nested deeper than 8"):
        read_design_record(save("[" * 200_000 + "]" * 200_000, tmp_path / "deeper.json"))
    # Brackets inside strings are names, not nesting.
    assert read_design_record(save(page_record(markers=["[[[[[[[[[[", *MARKERS[1:]]), tmp_path / "b.json"))


def test_files_at_the_size_limit_are_refused_in_bounded_time(tmp_path):
    # Escaped quotes in an unterminated string, brackets inside a string: the depth scan is linear
    # (a scan that retried strings at every quote took hours on the first).
    for name, text in {
        "quotes.json": '"' + '\\"' * (MAX_RECORD_BYTES // 2 - 1),
        "strings.json": "[" + ",".join(['"["'] * (MAX_RECORD_BYTES // 4 - 1)) + "]",
    }.items():
        path = save(text, tmp_path / name)
        assert path.stat().st_size <= MAX_RECORD_BYTES
        started = time.process_time()
        with pytest.raises(DesignRecordError, match=rf"{re.escape(name)}: (not JSON|expected a JSON object)"):
            read_design_record(path)
        assert time.process_time() - started < 5, name  # CPU seconds: linear, not quadratic


@pytest.mark.parametrize(
    "change, message",
    [
        (lambda r: r.update(format="gnome-model"),
         r"field format: expected 'gnome-designer-session' \(a session record exported by the guide designer\), "
         r"got the string 'gnome-model'"),
        (lambda r: r.pop("format"), r"field format is missing"),
        (lambda r: r.update(version=2), r"field version: expected 1 \(this gnoME reads version 1\), got the number 2"),
        (lambda r: r.update(version=True), r"field version: expected 1 .*got the boolean true"),
        (lambda r: r.update(n_dims=4), r"field n_dims: expected an integer from 2 to 3, got the number 4"),
        (lambda r: r.update(markers=["TT", "TT"]), r"field markers: names repeat: \['TT'\]"),
        (lambda r: r.update(degree=6), r"field degree: expected an integer from 1 to 5, got the number 6"),
        (lambda r: r.update(steps={}), r"field steps: expected a list of steps, got a JSON object"),
        (lambda r: r["steps"][1].update(step=3), r"field steps\[1\]\.step: expected 2 \(steps are numbered"),
        (lambda r: r["steps"][0]["guide"].update(markers="JAW"),
         r"field steps\[0\]\.guide\.markers: expected a non-empty list of strings, got the string 'JAW'"),
        (lambda r: r["steps"][0]["guide"].update(markers=["JAW", 3]),
         r"field steps\[0\]\.guide\.markers\[1\]: expected a non-empty string, got the number 3"),
        (lambda r: r["steps"][1]["guide"].update(markers=["UL", "CHIN"]),
         r"field steps\[1\]\.guide\.markers: 'CHIN' is not one of the record's markers"),
        (lambda r: r["steps"][0]["guide"].update(axes="yy"),
         r"field steps\[0\]\.guide\.axes: expected distinct letters of 'xyz' \(3-D data\), got the string 'yy'"),
        (lambda r: r["steps"][1]["explained"].pop("relative_variance"),
         r"field steps\[1\]\.explained\.relative_variance is missing"),
        (lambda r: r["steps"][1]["explained"].update(relative_variance=None),
         r"field steps\[1\]\.explained\.relative_variance: expected a finite number, got null"),
        (lambda r: r["steps"][0]["plain"].update(moves_most="TT"),
         r"field steps\[0\]\.plain\.moves_most: expected a list of strings"),
        (lambda r: r["steps"][0]["plain_pca"].update(variance_explained="0.5"),
         r"field steps\[0\]\.plain_pca\.variance_explained: expected a finite number, got the string '0\.5'"),
    ],
)
def test_a_record_of_another_format_or_a_wrong_field_is_refused_naming_the_field(tmp_path, change, message):
    record = copy.deepcopy(page_record())
    change(record)
    path = save(record, tmp_path / "record.json")
    with pytest.raises(DesignRecordError, match=rf"^design record {re.escape(str(path))}: {message}"):
        read_design_record(path)


def test_json_that_is_not_strict_json_is_refused(tmp_path):
    text = json.dumps(page_record(), indent=2)
    with pytest.raises(DesignRecordError, match=r"nan\.json: holds NaN, which is not JSON"):
        read_design_record(save(text.replace("12.25", "NaN"), tmp_path / "nan.json"))
    with pytest.raises(DesignRecordError, match=r"twice\.json: field 'degree' is given twice in one object"):
        read_design_record(save(text.replace('"degree": 3,', '"degree": 3, "degree": 1,'), tmp_path / "twice.json"))
    expected = r"list\.json: expected a JSON object of format 'gnome-designer-session', got a JSON list"
    with pytest.raises(DesignRecordError, match=expected):
        read_design_record(save("[]", tmp_path / "list.json"))
    with pytest.raises(DesignRecordError, match=r"long\.json: not readable as JSON: .*digits"):
        read_design_record(save(text.replace('"n_frames": 400', '"n_frames": ' + "9" * 5000), tmp_path / "long.json"))
    (tmp_path / "latin.json").write_bytes(text.replace("jaw", "m\u00e2choire").encode("latin-1"))
    with pytest.raises(DesignRecordError, match=r"latin\.json: not UTF-8 text \(byte \d+\)"):
        read_design_record(tmp_path / "latin.json")


def test_a_huge_file_is_refused_before_it_is_read(tmp_path):
    path = save(page_record(), tmp_path / "big.json")
    size = path.stat().st_size
    with pytest.raises(DesignRecordError, match=rf"big\.json: {size} bytes, more than the limit of {size - 1}$"):
        read_design_record(path, max_bytes=size - 1)
    assert read_design_record(path, max_bytes=size).steps
    with pytest.raises(DesignRecordError, match=r"gone\.json: no such file"):
        read_design_record(tmp_path / "gone.json")


def test_parse_names_the_source_it_is_given():
    with pytest.raises(DesignRecordError, match=r"^design record pasted: field format is missing$"):
        parse_design_record("{}", source="pasted")


# ----------------------------------------------------------------------------- against the run


def test_a_record_of_other_data_is_reported_not_refused():
    record = parse_design_record(json.dumps(page_record()))
    assert record_problems(record, MARKERS, n_dims=3, n_frames=400) == []
    problems = record_problems(record, ["TT", "TB", "TD", "UL"], n_dims=2, n_frames=399)
    assert problems == [
        "The record is of 3-D data; this run's frames are 2-D.",
        "The record was designed on 400 frames; this run has 399, so its numbers are of other data.",
        "2 of the record's 6 markers are not in this run's frames: LL, JAW.",
        "Step 1 (jaw): its guide's markers JAW are not in this run's frames, so this run cannot fit that guide.",
        "Step 2 (lips): its guide's markers LL are not in this run's frames, so this run cannot fit that guide.",
    ]


def hostile_record():
    markers = [*HOSTILE, "JAW"]
    guides = [(name, [name, "JAW"], "xyz") for name in HOSTILE]
    record = page_record(markers=markers, guides=guides)
    record["guide_set"] = HOSTILE[0]
    record["replayed_from"] = HOSTILE[1]
    return parse_design_record(json.dumps(record))


def test_the_audit_section_shows_every_name_from_the_record_as_text():
    record = hostile_record()
    problems = record_problems(record, ["JAW"], n_dims=3)
    with pd.option_context("display.max_colwidth", 200):  # as the audit notebook sets it
        table = design_steps(record)._repr_html_()
    cell = nbformat.v4.new_code_cell("display(...)", execution_count=1)
    cell.outputs = [
        nbformat.v4.new_output("display_data", data={"text/markdown": audit.design_record_markdown(record, problems),
                                                     "text/plain": "..."}),
        nbformat.v4.new_output("execute_result", data={"text/html": table, "text/plain": "..."}, execution_count=1),
    ]
    notebook = nbformat.v4.new_notebook(cells=[nbformat.v4.new_markdown_cell("# Audit"), cell])
    page = audit.notebook_html(notebook)
    # The page ships no script of its own that names could hide in: only those of nbconvert's template.
    shipped = len(Elements(audit.notebook_html(nbformat.v4.new_notebook())).scripts)
    text = "".join(assert_no_injected_markup(page, scripts=shipped).text)
    for name in HOSTILE:
        shown = " ".join(name.splitlines())
        # In the table (guide, markers) and the problems (marker list, step name, its markers); a
        # line break becomes a space in the Markdown only.
        assert text.count(shown) >= (3 if "\u2028" in name else 5), name
    assert "Guide set " + " ".join(HOSTILE[0].splitlines()) + ", replayed from the guide set " in text
    assert "It does not fit this run's data:" in text


def test_the_audit_section_of_a_record_that_fits():
    record = parse_design_record(json.dumps(page_record()))
    assert audit.design_record_markdown(record) == (
        "Guide set designed: 2 steps of degree 3 (cubic), designed on 400 frames of 6 markers in 3-D. "
        "Its markers are all in this run's frames."
    )


def notebook_cell(cell_id):
    notebook = nbformat.read(REPO / "workflow/notebooks/audit.py.ipynb", as_version=4)
    return next(cell.source for cell in notebook.cells if cell.get("id") == cell_id)


class Inputs(dict):
    """Snakemake's input of the notebook: attributes and get()."""

    __getattr__ = dict.__getitem__


def run_design_cell(inputs, frames):
    """The notebook's setup cell (its imports, its read_from), then its design cell, with what
    they display collected instead of shown."""
    shown = []
    namespace = {"snakemake": SimpleNamespace(input=Inputs(inputs))}
    options = ("display.max_rows", "display.max_colwidth", "display.precision")
    # The setup cell sets pandas' display options; they are put back after it.
    with pd.option_context(*(item for name in options for item in (name, pd.get_option(name)))):
        exec(notebook_cell("setup"), namespace)
        namespace.update(frames=frames, display=shown.append, Markdown=lambda text: ("markdown", text))
        exec(notebook_cell("design"), namespace)
    return shown


def test_the_audit_notebook_lists_each_record_named_in_its_input(tmp_path):
    frames = SimpleNamespace(markers=np.array(MARKERS[:-1]), coords=np.zeros((400, 5, 3)))
    paths = [str(save(page_record(), tmp_path / "a.json")), str(save(page_record(guides=()), tmp_path / "b.json"))]
    shown = run_design_cell({"design_records": paths}, frames)
    assert [item[0] if isinstance(item, tuple) else "table" for item in shown] == [
        "markdown", "markdown", "table", "markdown", "markdown", "table"]
    assert shown[0] == ("markdown", f"From <code>{audit.markdown_text(Path(paths[0]).as_posix())}</code>.")
    problem = "Step 1 (jaw): its guide's markers JAW are not in this run's frames, so this run cannot fit that guide."
    assert f"- {audit.markdown_text(problem)}" in shown[1][1].splitlines()
    assert shown[2]["guide"].tolist() == ["jaw", "lips"]
    assert shown[5].empty
    assert run_design_cell({}, frames) == [
        ("markdown", "The configuration names no design session records (`audit.design_records`), "
                     "so this section is empty.")]
    # A record that is not one stops the notebook with the reader's message.
    save("{", tmp_path / "cut.json")
    with pytest.raises(DesignRecordError, match=r"cut\.json: not JSON"):
        run_design_cell({"design_records": [str(tmp_path / "cut.json")]}, frames)
    # Every record is also in the table of files read, with its checksum.
    assert '*inputs.get("design_records", [])' in notebook_cell("files")


# ----------------------------------------------------------------------------- the config


def test_the_config_key_defaults_to_no_records_and_is_described():
    node = load_schema()["properties"]["audit"]["properties"]["design_records"]
    assert node["default"] == [] and "gnome-designer-session" in node["description"]
    assert f"{MAX_RECORD_BYTES // (1024 * 1024)} MiB" in node["description"]
    assert load_config(STUDY, check_files=False)["audit"]["design_records"] == []
    with pytest.raises(ConfigError, match=r"audit\.design_records"):
        load_config({**STUDY, "audit": {"design_records": [3]}}, check_files=False)


def test_a_missing_record_file_stops_the_run_naming_the_key(tmp_path):
    raw = {**STUDY, "audit": {"design_records": ["sessions/first.json", "sessions/gone.json"]}}
    (tmp_path / "sessions").mkdir()
    save(page_record(), tmp_path / "sessions" / "first.json")
    with pytest.raises(ConfigError) as caught:
        load_config(raw, base_dir=tmp_path)
    missing = f"config audit.design_records[1]: no such file 'sessions/gone.json' (in {tmp_path.resolve()})"
    assert missing in caught.value.problems
    assert not any("design_records[0]" in problem for problem in caught.value.problems)


def test_a_malformed_record_stops_the_run_before_any_work(tmp_path):
    raw = {**STUDY, "audit": {"design_records": ["sessions/broken.json"]}}
    (tmp_path / "sessions").mkdir()
    (tmp_path / "sessions" / "broken.json").write_text('{"format": "gnome-designer-session", "version": 1, "steps": [')
    with pytest.raises(ConfigError) as caught:
        load_config(raw, base_dir=tmp_path)
    assert any(
        problem.startswith("config audit.design_records[0]: ") and "broken.json" in problem
        for problem in caught.value.problems
    ), caught.value.problems
