# Helpers shared by the rules: file lists from config, and the library files
# each rule depends on (Snakemake reruns a rule when its script changes, not
# when a module it imports does).
import glob
from pathlib import Path

from snakemake.exceptions import WorkflowError

from gnome.animate import component_slug
from gnome.synth import CONSONANTS, VOWELS, utterance_ids


wildcard_constraints:
    model="[A-Za-z0-9_-]+",
    utterance="[A-Za-z0-9_-]+",


LIBRARY = Path(workflow.basedir) / "workflow" / "gnome"
STUDY_MODELS = ("plain-linear", "guided-linear", "plain-cubic", "guided-cubic")
MODELS = list(config["models"])
GUIDED_MODELS = [m for m in MODELS if config["models"][m]["guide_set"] is not None]


def library(*modules):
    """Paths of the library modules a rule imports, to make them its inputs."""
    return [
        str(LIBRARY / f"{name}.py")
        for name in ("__init__", "model", "_engine", "_kernels", *modules)
    ]


def simulated_utterances():
    simulation = config.get("simulation", {})
    return utterance_ids(
        simulation.get("vowels", VOWELS), simulation.get("consonants", CONSONANTS)
    )


def recording_files():
    """The C3D files of the session: simulated, or those config names (paths or globs)."""
    if config["corpus"]["simulate"]:
        return expand(
            "results/corpus/recordings/{utterance}.c3d",
            utterance=simulated_utterances(),
        )
    files = []
    for pattern in config["corpus"].get("recordings", []):
        matches = sorted(glob.glob(pattern)) if glob.has_magic(pattern) else [pattern]
        if not matches:
            raise WorkflowError(
                f"config corpus.recordings: the pattern {pattern!r} matches no file"
            )
        files.extend(matches)
    if not files:
        raise WorkflowError(
            "config corpus.recordings names no files, and corpus.simulate is false"
        )
    stems = {}
    for path in files:
        stem = Path(path).stem
        if stem in stems and stems[stem] != path:
            raise WorkflowError(
                f"config corpus.recordings: {stems[stem]} and {path} would both be utterance {stem!r}"
            )
        stems[stem] = path
    return list(dict.fromkeys(files))


def truth_file():
    """The CSV of true articulators, or None when the corpus has none."""
    if config["corpus"]["simulate"]:
        return "results/corpus/truth.csv"
    return config["corpus"].get("truth")


def guide_set(model):
    """The guide set of a model (a list of components), or None for a plain model."""
    name = config["models"][model]["guide_set"]
    if name is None:
        return None
    if name not in config["guide_sets"]:
        raise WorkflowError(
            f"config models.{model}.guide_set: {name!r} is not a guide set "
            f"(guide sets are: {', '.join(config['guide_sets'])})"
        )
    return config["guide_sets"][name]


def check_config():
    for model in MODELS:
        guides = guide_set(model)
        if guides is not None and len(guides) < config["n_components"]:
            raise WorkflowError(
                f"config models.{model}: guide set {config['models'][model]['guide_set']!r} has "
                f"{len(guides)} components but n_components is {config['n_components']}"
            )
    if config["claims"]["components"] > config["n_components"]:
        raise WorkflowError(
            f"config claims.components ({config['claims']['components']}) exceeds "
            f"n_components ({config['n_components']})"
        )


check_config()


def model_files():
    return expand("results/models/{model}.json", model=MODELS)


def figure(name):
    return {
        "png": f"results/figures/{name}.png",
        "svg": f"results/figures/{name}.svg",
    }


def final_outputs():
    outputs = [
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
    if config["alignment"].get("reference_markers"):
        # Without head reference markers (data already head-corrected) there is no fit to show.
        names.append("alignment_residual")
    for name in names:
        outputs += list(figure(name).values())
    if set(STUDY_MODELS) <= set(MODELS):
        outputs.append("results/evaluation/claims.csv")
    if truth_file() is not None:
        outputs.append("results/evaluation/ground_truth.csv")
    if len(config.get("guide_candidates", {})) >= config["n_components"]:
        outputs.append("results/guides/order.csv")
    outputs.append("results/guides/suggested.csv")
    outputs += animation_files()
    outputs += audit_files()
    outputs += expand("results/explorer/{model}.html", model=MODELS)
    return outputs


def model_degree(wildcards):
    return config["models"][wildcards.model]["degree"]


def model_guide_set_name(wildcards):
    return config["models"][wildcards.model]["guide_set"]


def model_guide_set(wildcards):
    return guide_set(wildcards.model)


def truth_input(wildcards):
    return {"truth": truth_file()}


def fig5_components():
    """The paper's Figure 5 shows the variance of components 5 and 6."""
    return [k for k in (5, 6) if k <= config["n_components"]] or [
        config["n_components"]
    ]


def reading_options():
    """How the recordings are read: format, reader options, cutting into utterances."""
    corpus = config["corpus"]
    return {
        "format": corpus.get("format"),
        "options": corpus.get("options", {}),
        "segments": corpus.get("segments"),
    }


def cleaning_options():
    """Keyword arguments of gnome.clean.clean_session from config."""
    cleaning = config["cleaning"]
    keep = config["alignment"].get("reference_markers", []) + cleaning["keep_markers"]
    return {
        "max_gap": cleaning["max_gap_frames"],
        "fill_method": cleaning["fill_method"],
        "remove_spikes": cleaning["remove_spikes"],
        "max_speed": cleaning["max_speed_mm_s"],
        "max_acceleration": cleaning["max_acceleration_mm_s2"],
        "selection_method": cleaning["selection"],
        "keep_markers": list(dict.fromkeys(keep)),
        "drop_markers": cleaning["drop_markers"],
        "keep_utterances": cleaning["keep_utterances"],
        "drop_utterances": cleaning["drop_utterances"],
    }


# ------------------------------------------------------------------ sweeps
SWEEP = config.get("sweep", {})
SWEEP_FIGURES = ["guide_sets", "degrees", "alignments"]


wildcard_constraints:
    alignment="[A-Za-z0-9_-]+",
    guide_set="[A-Za-z0-9_-]+",
    degree="[1-5]",
    by="guide_sets|degrees|alignments",


def sweep_combinations():
    """Every (alignment, guide set, degree) of the sweep, as dicts."""
    for name in SWEEP.get("guide_sets", []):
        if name != "plain" and name not in config["guide_sets"]:
            raise WorkflowError(
                f"config sweep.guide_sets: {name!r} is not a guide set "
                f"(guide sets are: plain, {', '.join(config['guide_sets'])})"
            )
    return [
        {"alignment": a, "guide_set": g, "degree": d}
        for a in SWEEP.get("alignments", [])
        for g in SWEEP.get("guide_sets", [])
        for d in SWEEP.get("degrees", [])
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
    first = {
        "alignment": SWEEP.get("alignments", ["kabsch"])[0],
        "guide_set": (
            "paper"
            if "paper" in SWEEP.get("guide_sets", [])
            else SWEEP.get("guide_sets", ["plain"])[0]
        ),
        "degree": 3 if 3 in SWEEP.get("degrees", []) else SWEEP.get("degrees", [1])[0],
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


def validation_settings():
    """The validation section of config, with its defaults where a config leaves it out."""
    return {
        "scheme": "k-fold",
        "k": 5,
        "seed": 0,
        "bootstrap": 200,
        **config.get("validation", {}),
    }


# ------------------------------------------------------------ animations and the audit
def component_names(model):
    """The component names a model will have: its guide set's, or c1, c2, ... for a plain model."""
    guides = guide_set(model)
    if guides is None:
        return [f"c{k + 1}" for k in range(config["n_components"])]
    return [component["name"] for component in guides[: config["n_components"]]]


def animation_files():
    """GIF, C3D and TRC of every component of every model."""
    return [
        f"results/animations/{model}/{component_slug(k, name)}.{extension}"
        for model in MODELS
        for k, name in enumerate(component_names(model))
        for extension in ("gif", "c3d", "trc")
    ]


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
    """What the audit notebook reads: the recordings, the configuration, each stage's tables."""
    inputs = {
        "recordings": recording_files(),
        "configfiles": config_files(),
        "selection": "results/clean/selection.csv",
        "availability": "results/clean/availability.csv",
        "filled": "results/clean/filled.csv",
        "spikes": "results/clean/spikes.csv",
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
    return inputs


def audit_files():
    return ["results/audit/audit.ipynb", "results/audit/audit.html"]
