# Helpers shared by the rules: file lists from config, and the library files
# each rule depends on (Snakemake reruns a rule when its script changes, not
# when a module it imports does).
import json
import os
from pathlib import Path

import pandas as pd
from snakemake.exceptions import WorkflowError

from gnome._imports import ImportWalkError, input_path, reached_files
from gnome.config import (
    check_recordings,
    RECORDINGS_COLUMNS,
    cleaning_arguments,
    markers_cell,
    recording_paths,
    recordings_table,
    textgrid_files,
)
from gnome.files import read_table
from gnome.reading import read_session
from gnome.resources import input_memory, recording_memory
from gnome.synth import MARKERS, utterance_ids

# OpenBLAS picks its kernels per CPU, and they round differently: every job uses the same
# ones, which any x86-64 CPU runs, so results have the same bytes on any such machine
# (docs/reproducibility.md). The workflow sets this for its jobs; it never reads it.
os.environ.update(OPENBLAS_CORETYPE="Nehalem")


wildcard_constraints:
    model="[A-Za-z0-9_-]+",
    utterance="[A-Za-z0-9_-]+",


LIBRARY = Path(workflow.basedir) / "workflow" / "gnome"
STUDY_MODELS = ("plain-linear", "guided-linear", "plain-cubic", "guided-cubic")
MODELS = list(config["models"])
GUIDED_MODELS = [m for m in MODELS if config["models"][m]["guide_set"] is not None]


def library(source):
    """The library files a rule's script or notebook reaches through its imports, as inputs.

    `source` is the path in the `script:` or `notebook:` directive beside it (relative
    to workflow/rules/). The modules are found by a static walk of the imports when the
    workflow is parsed (gnome._imports), so no list is kept by hand; the paths are
    relative to the working directory when the code lies inside it (docs/caching.md)."""
    script = Path(workflow.basedir) / "workflow" / "rules" / source
    if not script.is_file():
        raise WorkflowError(
            f"library({source!r}): there is no file {script}; give the path of the "
            "script: or notebook: directive, relative to workflow/rules/"
        )
    try:
        files = reached_files(
            script,
            LIBRARY,
            data_folders=[Path(workflow.basedir) / "workflow" / "schemas"],
        )
    except ImportWalkError as error:
        raise WorkflowError(str(error)) from None
    return [input_path(path, Path.cwd()) for path in files]


def simulated_utterances():
    simulation = config["simulation"]
    return utterance_ids(simulation["vowels"], simulation["consonants"])


def recording_files():
    """The recording files of the session: simulated, or those config names (paths or globs).

    The Snakefile's load_config has checked that every pattern matches a file."""
    if config["corpus"]["simulate"]:
        return expand(
            "results/corpus/recordings/{utterance}.c3d",
            utterance=simulated_utterances(),
        )
    return recording_paths(config)


def truth_file():
    """The CSV of true articulators, or None when the corpus has none."""
    if config["corpus"]["simulate"]:
        return "results/corpus/truth.csv"
    return config["corpus"]["truth"]


def guide_set(model):
    """The guide set of a model (a list of components), or None for a plain model."""
    name = config["models"][model]["guide_set"]
    return None if name is None else config["guide_sets"][name]


def model_files():
    return expand("results/models/{model}.json", model=MODELS)


def figure(name):
    return {
        "png": f"results/figures/{name}.png",
        "svg": f"results/figures/{name}.svg",
    }


def final_outputs():
    outputs = [
        SESSION_TABLE,
        "results/clean/selection.csv",
        "results/aligned/frames.npz",
        "results/evaluation/metrics.csv",
        *model_files(),
    ]
    names = [
        "availability",
        "fig1_marker_layout",
        "fig4_variance_explained",
        "fig5_component_variance",
        "fig6_relative_variance",
        "fig7_marker_error",
    ]
    names += [f"fig3_extremes/{model}" for model in GUIDED_MODELS]
    names += [f"marker_error_map/{model}" for model in MODELS]
    if config["alignment"]["reference_markers"]:
        # Without head reference markers (data already head-corrected) there is no fit to show.
        names.append("alignment_residual")
    for name in names:
        outputs += list(figure(name).values())
    if set(STUDY_MODELS) <= set(MODELS):
        outputs.append("results/evaluation/claims.csv")
    if truth_file() is not None:
        outputs.append("results/evaluation/ground_truth.csv")
    if len(config["guide_candidates"]) >= config["n_components"]:
        outputs.append("results/guides/order.csv")
    outputs.append("results/guides/suggested.csv")
    outputs += inspection_files()
    outputs += animation_files()
    outputs += audit_files()
    outputs += expand("results/explorer/{model}.html", model=MODELS)
    outputs.append("results/designer/index.html")
    outputs.append("results/aligned/frames.mat")
    outputs += expand("results/scores/{model}.csv", model=MODELS)
    return outputs


def model_degree(wildcards):
    return config["models"][wildcards.model]["degree"]


def model_guide_set_name(wildcards):
    return config["models"][wildcards.model]["guide_set"]


def model_guide_set(wildcards):
    return guide_set(wildcards.model)


def truth_input(wildcards):
    return {"truth": truth_file()}


def optional_truth_input(wildcards):
    """The truth file as input ``truth`` when the corpus has one, else nothing."""
    return {} if truth_file() is None else {"truth": truth_file()}


def intervals_input(wildcards):
    """The CSV of intervals, or the TextGrids, that cut the recordings into utterances, when
    config names them."""
    segments = config["corpus"]["segments"] or {}
    if segments.get("textgrid"):
        return {"textgrids": textgrid_files(config, recording_files())}
    return {"intervals": segments["intervals"]} if segments.get("intervals") else {}


def mesh_input(wildcards):
    """The mesh triangle file, when figures.mesh_triangles names one instead of listing triangles."""
    mesh = config["figures"]["mesh_triangles"]
    return {"mesh": mesh} if isinstance(mesh, str) else {}


def fig5_components():
    """The paper's Figure 5 shows the variance of components 5 and 6."""
    return [k for k in (5, 6) if k <= config["n_components"]] or [
        config["n_components"]
    ]


def reading_options():
    """How the recordings are read: format, reader options, cutting into utterances."""
    corpus = config["corpus"]
    return {
        "format": corpus["format"],
        "options": corpus["options"],
        "segments": corpus["segments"],
    }


def checked_config():
    """The config sections that name markers and utterances, checked against the recordings."""
    sections = ("alignment", "cleaning", "guide_sets", "guide_candidates", "figures")
    return {section: config[section] for section in sections}


SESSION_TABLE = "results/session/recordings.csv"
SESSION_READING = "results/session/reading.json"


def session_reading():
    """What the recordings table depends on besides the files' contents, as JSON would hold it."""
    reading = {
        # The table's layout: a table of another layout is read anew, never parsed.
        "table_columns": list(RECORDINGS_COLUMNS),
        "markers_cell": "json",
        "files": recording_files(),
        **reading_options(),
        "axes": config["corpus"]["axes"],
    }
    return json.loads(json.dumps(reading, sort_keys=True))


def session_table():
    """The recordings table: check_session's, when it is newer than the files and was made
    with the same files and reading options; else read from the recordings now (or, for the
    simulated speaker before it is simulated, its markers and utterance names)."""
    table, reading = Path(SESSION_TABLE), Path(SESSION_READING)
    inputs = [Path(path) for path in recording_files()]
    for named in intervals_input(None).values():
        inputs += [
            Path(path) for path in ([named] if isinstance(named, str) else named)
        ]
    if (
        table.is_file()
        and reading.is_file()
        and all(path.is_file() for path in inputs)
        and table.stat().st_mtime >= max(path.stat().st_mtime for path in inputs)
        and json.loads(reading.read_text()) == session_reading()
    ):
        return read_table(table)
    if config["corpus"]["simulate"] and not all(path.is_file() for path in inputs):
        names = simulated_utterances()
        return pd.DataFrame(
            {
                "file": [str(path) for path in inputs],
                "utterance": names,
                "n_frames": None,
                "rate_hz": config["simulation"]["rate_hz"],
                "n_dims": 3,
                "markers": markers_cell(MARKERS),
            }
        )
    options = reading_options()
    recordings = read_session(
        recording_files(),
        format=options["format"],
        options=options["options"],
        segments=options["segments"],
        axes=config["corpus"]["axes"],
    )
    return recordings_table(recordings)


def check_session_at_start():
    """Every marker and utterance the config names, checked against the recordings before
    any job runs (and before a dry run lists them); once, in the main process."""
    if not workflow.is_main_process:
        return
    try:
        problems = check_recordings(config, session_table())
    except ValueError as error:
        raise WorkflowError(str(error)) from None
    if problems:
        raise WorkflowError("\n".join(problems))


def cleaning_options():
    """Keyword arguments of gnome.clean.clean_session from config."""
    return cleaning_arguments(config)


# ------------------------------------------------------------------ sweeps
SWEEP = config["sweep"]
SWEEP_FIGURES = ["guide_sets", "degrees", "alignments"]


wildcard_constraints:
    alignment="[A-Za-z0-9_-]+",
    guide_set="[A-Za-z0-9_-]+",
    degree="[1-5]",
    by="guide_sets|degrees|alignments",


def sweep_combinations():
    """Every (alignment, guide set, degree) of the sweep, as dicts."""
    return [
        {"alignment": a, "guide_set": g, "degree": d}
        for a in SWEEP["alignments"]
        for g in SWEEP["guide_sets"]
        for d in SWEEP["degrees"]
    ]


def sweep_metric_files():
    return [
        "results/sweep/{alignment}/{guide_set}/degree{degree}/metrics.csv".format(**c)
        for c in sweep_combinations()
    ]


def sweep_alignment(wildcards):
    return {**config["alignment"], "method": wildcards.alignment}


def sweep_guide_set(wildcards):
    if wildcards.guide_set == "plain":
        return None
    return config["guide_sets"][wildcards.guide_set]


def sweep_fixed(wildcards):
    """What the other dimensions are held at in each sweep figure."""
    if not sweep_combinations():
        raise WorkflowError(
            "config sweep: no sweep is configured; give sweep.guide_sets, sweep.degrees "
            "and sweep.alignments"
        )
    first = {
        "alignment": SWEEP["alignments"][0],
        "guide_set": (
            "paper" if "paper" in SWEEP["guide_sets"] else SWEEP["guide_sets"][0]
        ),
        "degree": 3 if 3 in SWEEP["degrees"] else SWEEP["degrees"][0],
    }
    varied = {
        "guide_sets": "guide_set",
        "degrees": "degree",
        "alignments": "alignment",
    }[wildcards.by]
    return {"by": varied, **{k: v for k, v in first.items() if k != varied}}


def study_model_settings():
    """Degree and guide set (the list itself) of each of the study's four models."""
    return {
        model: {
            "degree": config["models"][model]["degree"],
            "guide_set": guide_set(model),
        }
        for model in STUDY_MODELS
        if model in config["models"]
    }


def study_guide_set_names():
    """How messages name the guide set of each of the study's guided models."""
    return {
        model: f"guide set {config['models'][model]['guide_set']!r}"
        for model in STUDY_MODELS
        if model in config["models"]
        and config["models"][model]["guide_set"] is not None
    }


def hand_made_order():
    """Component names of the guide set of the study's guided cubic model, in order."""
    model = (
        "guided-cubic"
        if "guided-cubic" in config["models"]
        else (GUIDED_MODELS or [None])[0]
    )
    guides = guide_set(model) if model else None
    return [c["name"] for c in guides] if guides else []


# ------------------------------------------------------------ animations and the audit
def animation_files():
    """The folder of each model's animations: GIF, C3D and TRC of every component (animate_model)."""
    return [f"results/animations/{model}" for model in MODELS]


def config_files():
    """The configuration files of this run, relative to the working directory where inside it."""
    here = Path.cwd().resolve()
    files = []
    for path in workflow.configfiles:
        path = Path(path).resolve()
        files.append(
            str(path.relative_to(here)) if path.is_relative_to(here) else str(path)
        )
    return list(dict.fromkeys(files))


def audit_inputs(wildcards):
    """What the audit notebook reads: the recordings, the configuration, each stage's tables, and the
    design records named in audit.design_records."""
    inputs = {
        "recordings": recording_files(),
        "configfiles": config_files(),
        "selection": "results/clean/selection.csv",
        "availability": "results/clean/availability.csv",
        "filled": "results/clean/filled.csv",
        "spikes": "results/clean/spikes.csv",
        "lowpass": "results/clean/lowpass.csv",
        "residual": "results/aligned/residual.csv",
        "flagged": "results/aligned/flagged.csv",
        "frames": "results/aligned/frames.npz",
        "metrics": "results/evaluation/metrics.csv",
        "models": model_files(),
    }
    if set(STUDY_MODELS) <= set(MODELS):
        inputs["claims"] = "results/evaluation/claims.csv"
    if truth_file() is not None:
        inputs["truth"] = truth_file()
        inputs["ground_truth"] = "results/evaluation/ground_truth.csv"
    if config["audit"]["design_records"]:
        inputs["design_records"] = config["audit"]["design_records"]
    return inputs


def audit_files():
    return ["results/audit/audit.ipynb", "results/audit/audit.html"]


# ------------------------------------------------------------ guide inspection sheets
INSPECTION_STEPS = list(range(1, config["n_components"] + 1))


def inspected_models():
    """Guide set -> the guided model whose steps its sheets show.

    The guided cubic model where it uses the guide set (the paper inspected the residuals of
    the model it built, gnoME), else the guided model of highest degree that uses it, the first
    in config order among equals. One set of sheets per guide set: the paper chose each guide
    once, for its model, and the sheets' paths name the guide set only."""
    chosen = {}
    for model in GUIDED_MODELS:
        name = config["models"][model]["guide_set"]
        degree = config["models"][model]["degree"]
        best = chosen.get(name)
        if (
            best is None
            or (model == "guided-cubic")
            or (best != "guided-cubic" and degree > config["models"][best]["degree"])
        ):
            chosen[name] = model
    return chosen


def inspection_files():
    """Every guide set's sheets (PNG) and numbers (CSV), for the default targets."""
    files = []
    for name in inspected_models():
        folder = f"results/guides/inspection/{name}"
        files += [f"{folder}/step-{k}.png" for k in INSPECTION_STEPS]
        files.append(f"{folder}/candidates.csv")
    return files


def inspected_model(wildcards):
    models = inspected_models()
    if wildcards.guide_set not in models:
        raise WorkflowError(
            f"results/guides/inspection/{wildcards.guide_set}: no model in config models uses guide set "
            f"{wildcards.guide_set!r}; the sheets inspect guide sets of guided models "
            f"({', '.join(models) or 'there are none'})"
        )
    return models[wildcards.guide_set]


def inspected_model_file(wildcards):
    return f"results/models/{inspected_model(wildcards)}.json"


def inspected_guide_set(wildcards):
    return config["guide_sets"][wildcards.guide_set]
