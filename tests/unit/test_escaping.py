"""Names full of HTML and script syntax on every page the workflow makes, and the names refused.

Each page is parsed as a browser parses it (html.parser); a name is safe when it comes out as
text: no element, attribute or script the page did not put there itself.
"""

from __future__ import annotations

import json
import re
from html.parser import HTMLParser
from pathlib import Path
from types import SimpleNamespace
from xml.etree import ElementTree

import nbformat
import numpy as np
import pandas as pd
import pytest
import yaml

from gnome import Model, audit
from gnome.config import ConfigError, check_recordings, load_config, markers_cell, script_breaker
from gnome.explorer import _json_for_script, explorer_page

REPO = Path(__file__).resolve().parents[2]

#: Names a hostile sender could give markers, utterances, components and models.
HOSTILE = [
    "<img src=x onerror=window.__pwned=1>",
    '"><svg onload=window.__pwned=1>',
    "'><script>window.__pwned=1</script>",
    "</script><script>window.__pwned=1</script>",
    "<!--<script>",
    "a&amp;b & 'c' \"d\"",
    "*bold* _em_ `code` [link](javascript:window.__pwned=1) # x",
    "line\u2028break\u2029",
]


class Elements(HTMLParser):
    """The elements of a page: tag names with their attributes, the text of each script, all text."""

    def __init__(self, page):
        super().__init__(convert_charrefs=True)
        self.tags, self.scripts, self.text, self._in_script = [], [], [], False
        self.feed(page)
        self.close()

    def handle_starttag(self, tag, attrs):
        self.tags.append((tag, dict(attrs)))
        if tag == "script":
            self._in_script = True
            self.scripts.append("")

    def handle_endtag(self, tag):
        if tag == "script":
            self._in_script = False

    def handle_data(self, data):
        if self._in_script:
            self.scripts[-1] += data
        else:
            self.text.append(data)

    def handlers(self):
        """Event handler attributes (onerror, onload, ...), and javascript: links."""
        found = [(tag, name) for tag, attrs in self.tags for name in attrs if name.lower().startswith("on")]
        found += [
            (tag, value) for tag, attrs in self.tags for value in attrs.values()
            if value and value.strip().lower().startswith("javascript:")
        ]
        return found


def assert_no_injected_markup(page, *, scripts):
    elements = Elements(page)
    assert elements.handlers() == []
    assert not any(tag in ("img", "svg", "iframe", "object", "embed") for tag, _ in elements.tags)
    assert len(elements.scripts) == scripts
    kinds = [attrs.get("type") for tag, attrs in elements.tags if tag == "script"]
    for kind, text in zip(kinds, elements.scripts):
        if kind == "application/json":
            json.loads(text)  # data, read whole: a name did not end the element early
        else:
            assert "__pwned" not in text
    return elements


# ----------------------------------------------------------------------------- the audit


@pytest.mark.parametrize("name", HOSTILE)
def test_markdown_text_renders_as_exactly_the_name(name):
    from nbconvert.filters import markdown2html

    rendered = markdown2html(f"Head reference markers: {audit.markdown_text(name)}.")
    elements = Elements(rendered)
    assert [tag for tag, _ in elements.tags] == ["p"]
    assert "".join(elements.text).strip() == f"Head reference markers: {' '.join(name.splitlines())}."


def hostile_notebook():
    """A notebook executed as the audit is: Markdown with names, a table of names, printed YAML."""
    table = pd.DataFrame({"kind": ["marker"] * len(HOSTILE), "name": HOSTILE, "reason": HOSTILE})
    table.index = pd.Index(HOSTILE, name=HOSTILE[0])
    with pd.option_context("display.max_colwidth", 200):  # as the audit notebook sets it
        html_table = table._repr_html_()
    names = ", ".join(audit.markdown_text(name) for name in HOSTILE)
    paths = ", ".join(f"<code>{audit.markdown_text('results/' + name)}</code>" for name in HOSTILE)
    cell = nbformat.v4.new_code_cell("display(...)", execution_count=1)
    cell.outputs = [
        nbformat.v4.new_output("display_data", data={"text/markdown": f"From {paths}.", "text/plain": "..."}),
        nbformat.v4.new_output("display_data", data={"text/markdown": f"Markers: {names}.", "text/plain": "..."}),
        nbformat.v4.new_output(
            "execute_result", data={"text/html": html_table, "text/plain": "..."}, execution_count=1
        ),
        nbformat.v4.new_output("stream", name="stdout", text=yaml.safe_dump({"markers": HOSTILE}, allow_unicode=True)),
    ]
    return nbformat.v4.new_notebook(cells=[nbformat.v4.new_markdown_cell("# Audit"), cell])


def test_the_audit_page_shows_every_name_as_text():
    page = audit.notebook_html(hostile_notebook())
    # The page ships no script of its own that names could hide in: only those of nbconvert's template.
    shipped = len(Elements(audit.notebook_html(nbformat.v4.new_notebook())).scripts)
    elements = assert_no_injected_markup(page, scripts=shipped)
    text = "".join(elements.text)
    for name in HOSTILE:
        # In the Markdown (twice, a line break as a space), and the table (three times).
        assert text.count(" ".join(name.splitlines())) >= (2 if "\u2028" in name else 5), name


def test_the_audit_notebook_escapes_the_names_it_writes_as_markdown():
    notebook = nbformat.read(REPO / "workflow/notebooks/audit.py.ipynb", as_version=4)
    sources = "\n".join(cell.source for cell in notebook.cells if cell.cell_type == "code")
    # Every Markdown output that interpolates something passes names through markdown_text.
    for call in re.findall(r"Markdown\((f?\".*?\")\)", sources):
        if "{" in call and call.startswith("f"):
            assert "markdown_text" in sources
    assert 'Markdown("Head reference markers: " + ", ".join(snakemake.params' not in sources
    assert "audit.markdown_text(marker) for marker in snakemake.params.reference_markers" in sources
    assert "audit.markdown_text(Path(path).as_posix())" in sources


# ----------------------------------------------------------------------------- the explorer


@pytest.mark.parametrize("name", HOSTILE)
def test_json_for_script_holds_no_markup_and_reads_back_exactly(name):
    value = {name: [name, {"markers": [name]}]}
    text = _json_for_script(value)
    assert not set(text) & set("<>&") and text.isascii()
    assert "\u2028" not in text and "\u2029" not in text
    assert json.loads(text) == value


def hostile_page():
    rng = np.random.default_rng(3)
    markers = [f"{name} {k}" for k, name in enumerate(HOSTILE[:6])]
    coords = rng.normal(size=(60, len(markers), 3)) + np.arange(len(markers))[None, :, None] * 10
    names = [HOSTILE[0], HOSTILE[1]]
    model = Model(2, degree=3, guides=[[0, 1, 2], list(range(3 * len(markers)))], component_names=names)
    model.fit(coords.reshape(60, -1))
    document = {**model.to_dict(markers=markers, n_dims=3), "model": HOSTILE[3], "guide_set": HOSTILE[2]}
    flat = coords.reshape(60, -1)
    trajectories = [(HOSTILE[k], np.arange(30), model.transform(flat[30 * i : 30 * (i + 1)])) for i, k in enumerate((4, 5))]
    return explorer_page(document, triangles=[[0, 1, 2]], trajectories=trajectories, rate_hz=50.0), document


def test_the_explorer_page_shows_every_name_as_text():
    page, document = hostile_page()
    elements = assert_no_injected_markup(page, scripts=5)
    text = "".join(elements.text)
    for name in (HOSTILE[0], HOSTILE[1], HOSTILE[3], HOSTILE[4], HOSTILE[5]):
        assert name in text, name
    # The four data elements are JSON that reads back as the document; the fifth is the page's code.
    embedded = [tag for tag in elements.tags if tag[0] == "script"]
    assert [attrs.get("id") for _, attrs in embedded] == ["gnome-model", "gnome-mesh", "gnome-trajectories", "gnome-view", None]
    assert json.loads(elements.scripts[0]) == json.loads(json.dumps(document))
    assert [t["name"] for t in json.loads(elements.scripts[2])] == [HOSTILE[4], HOSTILE[5]]
    assert "innerHTML" not in elements.scripts[4] and "insertAdjacentHTML" not in elements.scripts[4]


# ----------------------------------------------------------------------------- figures and captions

#: The SVG elements matplotlib draws a figure with: no script, image or foreign object.
SVG_DRAWING = {"svg", "metadata", "RDF", "Work", "type", "format", "defs", "style", "g", "path", "use", "clipPath", "rect"}


def test_svg_text_is_escaped(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from gnome.figures.style import save_figure

    figure, axes = plt.subplots()
    axes.set_title(HOSTILE[3])
    axes.set_xlabel(HOSTILE[0])
    axes.text(0.5, 0.5, HOSTILE[1])
    axes.legend([axes.plot([0, 1])[0]], [HOSTILE[2]])
    save_figure(figure, tmp_path / "f.png", tmp_path / "f.svg")
    plt.close(figure)
    svg = (tmp_path / "f.svg").read_text()
    # Text is drawn as paths, each name kept only in an XML comment, escaped.
    elements = list(ElementTree.fromstring(svg).iter())
    assert {element.tag.split("}")[-1] for element in elements} <= SVG_DRAWING
    assert not [name for element in elements for name in element.attrib if name.lower().startswith("on")]
    assert "&lt;/script&gt;&lt;script&gt;window.__pwned=1" in svg  # the title, as text


def test_the_alignment_caption_shows_reference_markers_as_text():
    """The caption rendered as Snakemake renders it: Jinja, then docutils to HTML."""
    from docutils.core import publish_parts
    from jinja2 import Environment

    names = [*HOSTILE[:3], "`x <javascript:window.__pwned=1>`_", "*RT* MP", ".. raw:: html", "a\\b"]
    template = (REPO / "workflow/report/alignment_residual.rst").read_text()
    snakemake = SimpleNamespace(config={"alignment": {"reference_markers": names, "reference": "mean"}})
    text = Environment(trim_blocks=True, lstrip_blocks=True).from_string(template).render(snakemake=snakemake)
    body = publish_parts(text, writer="html")["body"]
    elements = assert_no_injected_markup(body, scripts=0)
    assert [tag for tag, _ in elements.tags] == ["p"]
    assert ", ".join(names) in " ".join("".join(elements.text).split())


# ----------------------------------------------------------------------------- refused at parse time


def study():
    return yaml.safe_load((REPO / "config.yaml").read_text())


@pytest.mark.parametrize(
    "text, found", [("RT</script>", "</"), ("a<!--b", "<!--"), ("<!--</", "<!--"), ("</<!--", "</"), ("<img>", None)]
)
def test_script_breaker_finds_the_first_sequence(text, found):
    assert script_breaker(text) == found


def test_config_strings_that_would_break_out_of_a_script_are_refused():
    raw = study()
    raw["alignment"]["reference_markers"][0] = "RTMP</script><script>window.__pwned=1//"
    raw["guide_sets"]["paper"][1]["name"] = "lips<!--"
    raw["alignment"]["weights"] = {"FHC</x": 1.0}
    with pytest.raises(ConfigError) as error:
        load_config(raw, check_files=False)
    problems = error.value.problems
    assert any(
        re.fullmatch(
            r"config alignment\.reference_markers\[0\]: 'RTMP</script><script>window\.__pwned=1//' holds '</', "
            r"which would break out of the <script> element that Snakemake's report embeds rule parameters in, "
            r"unescaped; use a name without '</' or '<!--'",
            problem,
        )
        for problem in problems
    ), problems
    assert any(p.startswith("config guide_sets.paper[1].name: 'lips<!--' holds '<!--'") for p in problems), problems
    assert any(p.startswith("config alignment.weights: the key 'FHC</x' holds '</'") for p in problems), problems


def test_names_with_html_that_cannot_break_out_are_accepted():
    raw = study()
    raw["guide_sets"]["paper"][0]["name"] = HOSTILE[0]
    raw["guide_sets"]["paper"][1]["name"] = HOSTILE[1]
    config = load_config(raw, check_files=False)
    assert config["guide_sets"]["paper"][0]["name"] == HOSTILE[0]


def test_recording_files_whose_paths_would_break_out_of_a_script_are_refused():
    config = load_config(study(), check_files=False)
    table = pd.DataFrame(
        {
            "file": ["c3d/a<!--b.c3d", "c3d/x</y.c3d"],
            "utterance": ["a", "y"],
            "n_frames": [10, 10],
            "rate_hz": [100.0, 100.0],
            "n_dims": [3, 3],
            "markers": [markers_cell(["RTMP", "LTMP", "FHC", "NSR"])] * 2,
        }
    )
    problems = check_recordings(config, table)
    assert problems[:2] == [
        "recording file 'c3d/a<!--b.c3d': its path holds '<!--', which would break out of the <script> element "
        "that Snakemake's report lists rule inputs in, unescaped; rename the file or folder",
        "recording file 'c3d/x</y.c3d': its path holds '</', which would break out of the <script> element "
        "that Snakemake's report lists rule inputs in, unescaped; rename the file or folder",
    ]


@pytest.mark.parametrize(
    "section, settings, message",
    [
        ("figures", {"extreme_components": 50}, r"config figures\.extreme_components: 50 exceeds n_components \(6\)"),
        ("figures", {"extreme_components": 0}, r"config figures\.extreme_components: 0 is less than the minimum, 1"),
        ("claims", {"components": 7}, r"config claims\.components: 7 exceeds n_components \(6\)"),
        ("claims", {"components": 1}, r"config claims\.components: 1 is less than the minimum, 2"),
        ("claims", {"variance_tolerance": 1.5}, r"config claims\.variance_tolerance: 1\.5 is more than the maximum, 1"),
        ("claims", {"variance_tolerance": -0.1}, r"config claims\.variance_tolerance: -0\.1 is less than the minimum, 0"),
        (
            "claims",
            {"relative_variance_threshold": 2},
            r"config claims\.relative_variance_threshold: 2 is more than the maximum, 1",
        ),
        (
            "figures",
            {"mesh_triangles": [["ULC", "LMC", "ULC"]]},
            r"config figures\.mesh_triangles\[0\]: names the marker 'ULC' twice; a triangle joins three different markers",
        ),
        ("cleaning", {"min_utterance_frames": 0}, r"config cleaning\.min_utterance_frames: 0 is less than the minimum, 1"),
    ],
)
def test_out_of_range_figure_claim_and_cleaning_settings_are_refused(section, settings, message):
    raw = study()
    raw.setdefault(section, {}).update(settings)
    with pytest.raises(ConfigError, match=message):
        load_config(raw, check_files=False)


def test_the_minimum_utterance_length_has_a_schema_default():
    from gnome.clean import DEFAULT_MIN_UTTERANCE_FRAMES

    config = load_config(study(), check_files=False)
    assert config["cleaning"]["min_utterance_frames"] == DEFAULT_MIN_UTTERANCE_FRAMES == 4
