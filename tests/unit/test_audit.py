"""Tests of gnome.audit: the tables of the audit notebook, and the cleaning and rendering of it."""

from __future__ import annotations

import hashlib
import platform
import re
from importlib import metadata

import nbformat
import numpy as np
import pandas as pd
import pytest

from gnome import audit
from gnome.frames import Frames


def test_sha256_equals_hashlib_on_the_whole_file(tmp_path):
    data = np.random.default_rng(1).integers(0, 256, size=300_001, dtype=np.uint8).tobytes()
    path = tmp_path / "recording.c3d"
    path.write_bytes(data)
    expected = hashlib.sha256(data).hexdigest()
    assert audit.sha256_file(path) == expected
    # Read in many blocks, the last one short: the same digest.
    assert audit.sha256_file(path, chunk_bytes=4096) == expected
    (tmp_path / "empty").write_bytes(b"")
    assert audit.sha256_file(tmp_path / "empty") == hashlib.sha256(b"").hexdigest()
    with pytest.raises(ValueError, match="no such file: .*missing.c3d"):
        audit.sha256_file(tmp_path / "missing.c3d")


def test_file_checksums_name_files_inside_the_root_relative_to_it(tmp_path):
    (tmp_path / "recordings").mkdir()
    first, second = tmp_path / "recordings" / "a-p-a.c3d", tmp_path / "recordings" / "i-t-i.c3d"
    first.write_bytes(b"first")
    second.write_bytes(b"second file")
    outside = tmp_path.parent / f"{tmp_path.name}-outside.csv"
    outside.write_text("x\n")
    try:
        table = audit.file_checksums([second, first, second, outside], root=tmp_path)
    finally:
        outside.unlink()
    assert table.columns.tolist() == ["file", "bytes", "sha256"]
    assert table["file"].tolist() == ["recordings/i-t-i.c3d", "recordings/a-p-a.c3d", outside.as_posix()]
    assert table["bytes"].tolist() == [11, 5, 2]
    assert table["sha256"].tolist() == [
        hashlib.sha256(b"second file").hexdigest(),
        hashlib.sha256(b"first").hexdigest(),
        hashlib.sha256(b"x\n").hexdigest(),
    ]
    with pytest.raises(ValueError, match="file_checksums: no such file: .*nothing.c3d"):
        audit.file_checksums([tmp_path / "nothing.c3d"])


def test_package_versions_list_every_installed_distribution_once_by_name():
    table = audit.package_versions()
    assert table.columns.tolist() == ["package", "version"]
    names = table["package"].tolist()
    assert names == sorted(set(names)), "sorted by name, each once"
    assert all(re.fullmatch(r"[a-z0-9]+(-[a-z0-9]+)*", name) for name in names), names
    installed = {}
    for distribution in metadata.distributions():
        if distribution.metadata["Name"]:
            installed.setdefault(re.sub(r"[-_.]+", "-", distribution.metadata["Name"]).lower(), distribution.version)
    assert dict(zip(table["package"], table["version"])) == installed
    versions = dict(zip(table["package"], table["version"]))
    assert versions["numpy"] == np.__version__
    assert versions["pandas"] == pd.__version__
    # The packages that compute the fits, which the audit once left out.
    for name in ("gnome-workflow", "numba", "llvmlite", "threadpoolctl", "scipy", "snakemake"):
        assert versions[name] == metadata.version(name)


def platform_values(table):
    assert table.columns.tolist() == ["section", "name", "value"]
    assert all(isinstance(value, str) for value in table.to_numpy().ravel())
    assert not table.duplicated(["section", "name"]).any()
    return {(section, name): value for section, name, value in table.to_numpy()}


def test_platform_table_records_the_python_build_the_os_and_numbas_target():
    import llvmlite.binding
    import numba

    values = platform_values(audit.platform_table())
    assert values["python", "version"] == platform.python_version()
    assert values["python", "implementation"] == platform.python_implementation()
    assert values["python", "build"] == ", ".join(platform.python_build())
    assert values["python", "compiler"] == platform.python_compiler()
    assert values["os", "platform"] == platform.platform()
    assert values["os", "libc"] == " ".join(part for part in platform.libc_ver() if part)
    assert values["os", "machine"] == platform.machine()
    assert values["numba", "version"] == numba.__version__
    assert values["numba", "threading layer"] == numba.threading_layer()
    assert values["numba", "threads launched"] == str(numba.config.NUMBA_NUM_THREADS)
    host = llvmlite.binding.get_host_cpu_name()
    assert values["numba", "host CPU (llvmlite)"] == host
    if numba.config.CPU_NAME is None:
        assert (values["numba", "target CPU"], values["numba", "target CPU from"]) == (host, "host")
        assert values["numba", "target CPU features"] == numba.core.codegen.get_host_cpu_features()


def test_platform_table_follows_numba_cpu_name_and_the_thread_variables(monkeypatch):
    import numba

    # What NUMBA_CPU_NAME=generic sets when numba reads its environment.
    monkeypatch.setattr(numba.config, "CPU_NAME", "generic")
    monkeypatch.setattr(numba.config, "CPU_FEATURES", "")
    monkeypatch.setenv("OPENBLAS_CORETYPE", "Prescott")
    monkeypatch.setenv("NUMBA_CPU_NAME", "generic")
    monkeypatch.delenv("OMP_NUM_THREADS", raising=False)
    values = platform_values(audit.platform_table())
    assert values["numba", "target CPU"] == "generic"
    assert values["numba", "target CPU from"] == "NUMBA_CPU_NAME"
    assert values["numba", "target CPU features"] == ""
    assert values["environment", "OPENBLAS_CORETYPE"] == "Prescott"
    assert values["environment", "NUMBA_CPU_NAME"] == "generic"
    assert values["environment", "OMP_NUM_THREADS"] == "unset"
    assert {name for section, name in values if section == "environment"} == set(audit.THREAD_AND_TARGET_VARIABLES)


def test_platform_table_lists_each_blas_and_openmp_library_with_its_threads_now():
    from threadpoolctl import threadpool_info, threadpool_limits

    table = audit.platform_table()
    libraries = sorted(threadpool_info(), key=lambda info: (info["user_api"], info["filepath"]))
    # numpy's and scipy's BLAS at least; numba's threading layer may add an OpenMP library.
    assert sum(info["user_api"] == "blas" for info in libraries) >= 1
    values = platform_values(table)
    sections = [section for section in dict.fromkeys(table["section"]) if section.startswith(("blas", "openmp"))]
    assert len(sections) == len(libraries)
    for section, info in zip(sections, libraries):
        assert section.startswith(info["user_api"] + " ")
        assert values[section, "library"] == info["internal_api"]
        assert values[section, "threads"] == str(info["num_threads"])
        assert values[section, "version"] == (info.get("version") or "unknown")
        shown = values[section, "file"]
        assert shown == info["filepath"] or info["filepath"].endswith(shown.removeprefix("sys.prefix/"))
    with threadpool_limits(limits=1, user_api="blas"):
        limited = platform_values(audit.platform_table())
    assert all(limited[section, "threads"] == "1" for section in sections if section.startswith("blas"))


SELECTION = pd.DataFrame(
    {
        "kind": ["marker", "marker", "marker", "utterance", "utterance"],
        "name": ["CHN", "RFH", "ULC", "a-p-a", "a-t-a"],
        "kept": [True, False, True, True, False],
        "reason": [np.nan, "incomplete in 2 of 2 utterances", np.nan, np.nan, "unfilled gaps in RFH"],
    }
)


def test_selection_counts_count_kept_and_dropped_markers_and_utterances():
    table = audit.selection_counts(SELECTION)
    assert table.to_dict("index") == {
        "marker": {"kept": 2, "dropped": 1, "total": 3},
        "utterance": {"kept": 1, "dropped": 1, "total": 2},
    }


def test_marker_cleaning_sums_over_utterances_in_the_markers_order():
    availability = pd.DataFrame({"utterance": ["a-p-a", "a-t-a"], "RFH": [0.5, 0.7], "CHN": [1.0, 1.0], "ULC": [1.0, 0.9]})
    filled = pd.DataFrame({"utterance": ["a-p-a", "a-t-a"], "RFH": [3, 4], "CHN": [0, 2], "ULC": [1, 1]})
    spikes = pd.DataFrame({"utterance": ["a-p-a", "a-t-a"], "RFH": [0, 1], "CHN": [0, 0], "ULC": [2, 0]})
    table = audit.marker_cleaning(availability, filled, spikes, SELECTION)
    assert table.index.tolist() == ["RFH", "CHN", "ULC"]
    assert table["kept"].tolist() == [False, True, True]
    assert table["reason"].tolist() == ["incomplete in 2 of 2 utterances", "", ""]
    np.testing.assert_allclose(table["mean_availability"], [0.6, 1.0, 0.95])
    assert table["filled_samples"].tolist() == [7, 2, 2]
    assert table["removed_spikes"].tolist() == [1, 0, 2]
    with pytest.raises(ValueError, match=r"selection names no marker\(s\) \['LLC'\]"):
        audit.marker_cleaning(availability.assign(LLC=1.0), filled.assign(LLC=0), spikes.assign(LLC=0), SELECTION)
    with pytest.raises(ValueError, match=r"filled lacks the column\(s\) \['ULC'\]"):
        audit.marker_cleaning(availability, filled.drop(columns="ULC"), spikes, SELECTION)


def test_residual_summary_and_the_worst_utterances():
    residual = pd.DataFrame(
        {"utterance": ["a"] * 4 + ["b"] * 2, "frame": [0, 1, 2, 3, 0, 1], "rms_mm": [0.1, 0.2, 0.3, 0.4, 0.9, 0.7]}
    )
    flagged = pd.DataFrame({"flagged": [False, False, False, False, True, False]})
    summary = dict(zip(*audit.residual_summary(residual, flagged).T.to_numpy()))
    assert summary["frames"] == 6 and isinstance(summary["frames"], int)
    assert summary["utterances"] == 2
    assert summary["mean residual (mm)"] == pytest.approx(2.6 / 6)
    assert summary["median residual (mm)"] == pytest.approx(0.35)
    assert summary["95th percentile (mm)"] == pytest.approx(np.percentile([0.1, 0.2, 0.3, 0.4, 0.9, 0.7], 95))
    assert summary["maximum (mm)"] == pytest.approx(0.9)
    assert summary["flagged frames"] == 1
    worst = audit.worst_utterances(residual, n=1)
    assert worst.index.tolist() == ["b"]
    assert worst.loc["b"].to_dict() == pytest.approx({"frames": 2, "mean_mm": 0.8, "max_mm": 0.9})
    with pytest.raises(ValueError, match=r"residual lacks the column\(s\) \['rms_mm'\]"):
        audit.residual_summary(residual.drop(columns="rms_mm"))


def test_frames_claims_and_ground_truth_summaries():
    frames = Frames(coords=np.zeros((5, 3, 2)), markers=["A", "B", "C"], utterance=["a", "a", "b", "b", "c"],
                    frame=[0, 1, 0, 1, 0])
    assert audit.frames_summary(frames).set_index("quantity")["value"].to_dict() == {
        "frames": 5, "markers": 3, "dimensions per marker": 2, "utterances": 3,
    }
    claims = pd.DataFrame({"claim": ["x"], "statement": ["cubic beats linear"], "holds": [True],
                           "heldout_holds": [False], "numbers": ["0.99 > 0.98"]})
    assert audit.claims_summary(claims).columns.tolist() == ["statement", "holds", "heldout_holds", "numbers"]
    truth = pd.DataFrame({"model": ["m", "m"], "component": [1, 1], "component_name": ["jaw", "jaw"],
                          "articulator": ["jaw_open", "lip_round"], "r": [-0.97, 0.1], "best": [True, False]})
    best = audit.ground_truth_summary(truth)
    assert best.to_dict("records") == [
        {"model": "m", "component": 1, "component_name": "jaw", "articulator": "jaw_open", "r": -0.97}
    ]


def executed_notebook():
    """A notebook as Snakemake's notebook directive leaves it: a preamble cell with the job's
    paths, execution times in the cell metadata, outputs."""
    notebook = nbformat.v4.new_notebook()
    preamble = nbformat.v4.new_code_cell("import os; os.chdir(r'/tmp/pytest-7/study'); snakemake = ...")
    preamble.metadata["tags"] = ["snakemake-job-properties"]
    preamble.execution_count = 1
    # Cells of the notebook's source keep their ids; Snakemake's preamble cell gets a random one.
    table = nbformat.v4.new_code_cell("audit.package_versions()", execution_count=2, id="versions")
    table.metadata["execution"] = {"iopub.execute_input": "2026-12-13T18:10:41.1Z", "shell.execute_reply": "2026-12-13T18:10:42.0Z"}
    table.outputs = [nbformat.v4.new_output("execute_result", {"text/plain": "python 3.11", "text/html": "<table><tr><td>checksum 4d9399e8</td></tr></table>"}, execution_count=2)]
    notebook.cells = [preamble, nbformat.v4.new_markdown_cell("# Audit", id="title"), table]
    notebook.metadata["papermill"] = {"start_time": "2026-12-13T18:10:40", "input_path": "/tmp/x.ipynb"}
    return notebook


def test_the_cleaned_notebook_keeps_the_outputs_and_drops_paths_and_times():
    executed = executed_notebook()
    cleaned = audit.clean_notebook(executed)
    nbformat.validate(cleaned)
    text = nbformat.writes(cleaned)
    assert "/tmp/pytest-7" not in text and "2026-12-13" not in text
    preamble, title, table = cleaned.cells
    assert preamble.source == audit.PREAMBLE_NOTE and preamble.id == "snakemake-preamble"
    assert preamble.metadata["tags"] == ["snakemake-job-properties"]
    assert title.source == "# Audit"
    assert table.outputs == executed.cells[2].outputs and table.execution_count == 2
    # The executed notebook itself is left alone, and cleaning twice changes nothing.
    assert "/tmp/pytest-7" in executed.cells[0].source
    assert nbformat.writes(audit.clean_notebook(cleaned)) == text
    # Two runs in different folders at different times give the same notebook.
    other = executed_notebook()
    other.cells[0].source = "import os; os.chdir(r'/home/someone/study'); snakemake = ..."
    other.cells[2].metadata["execution"] = {"iopub.execute_input": "2027-01-01T00:00:00Z"}
    assert nbformat.writes(audit.clean_notebook(other)) == text


def test_notebook_errors_name_the_cell_and_the_error():
    notebook = executed_notebook()
    assert audit.notebook_errors(notebook) == []
    notebook.cells[2].outputs.append(nbformat.v4.new_output("error", ename="KeyError", evalue="'truth'", traceback=[]))
    assert audit.notebook_errors(notebook) == ["cell 2: KeyError: 'truth'"]


def test_the_html_page_shows_the_outputs_and_loads_nothing_from_the_network():
    notebook = audit.clean_notebook(executed_notebook())
    page = audit.notebook_html(notebook, title="gnoME audit")
    assert "checksum 4d9399e8" in page and "<title>gnoME audit</title>" in page
    assert not re.search(r"<script[^>]+src=", page), re.findall(r"<script[^>]+src=[^>]+>", page)
    assert not re.search(r"<link[^>]+href=\"?https?:", page)
    assert "@import url(http" not in page
    assert audit.notebook_html(notebook, title="gnoME audit") == page
