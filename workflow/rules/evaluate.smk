# Measures of every model, the paper's claims, and the ground truth of a simulation.
from gnome.folds import check_scheme_names

# A fold scheme that the utterance names cannot support stops the workflow here, not after
# cleaning (only leave-one-vowel-out asks something of the names).
if config["validation"]["scheme"] == "leave-one-vowel-out" and workflow.is_main_process:
    try:
        check_scheme_names(session_table()["utterance"], config["validation"]["scheme"])
    except ValueError as error:
        raise WorkflowError(str(error)) from None


localrules:
    check_claims,


rule evaluate_models:
    input:
        frames="results/aligned/frames.npz",
        models=model_files(),
        library=library("../scripts/evaluate_models.py"),
    output:
        metrics=report(
            "results/evaluation/metrics.csv",
            caption="../report/metrics.rst",
            category="5 Evaluation",
        ),
    log:
        "results/logs/evaluate_models.log",
    benchmark:
        "results/benchmarks/evaluate_models.tsv"
    threads: 1
    resources:
        mem_mb=input_memory(floor_mb=1000, copies=16),
        runtime=10,
    params:
        models=MODELS,
    script:
        "../scripts/evaluate_models.py"


rule estimate_noise_floor:
    input:
        frames="results/aligned/frames.npz",
        library=library("../scripts/estimate_noise_floor.py"),
    output:
        noise=report(
            "results/evaluation/noise_floor.csv",
            caption="../report/noise_floor.rst",
            category="5 Evaluation",
        ),
    log:
        "results/logs/estimate_noise_floor.log",
    threads: 1
    resources:
        mem_mb=input_memory(floor_mb=1000, copies=16),
        runtime=10,
    script:
        "../scripts/estimate_noise_floor.py"


rule validate_models:
    input:
        unpack(optional_truth_input),
        frames="results/aligned/frames.npz",
        selection="results/clean/selection.csv",
        library=library("../scripts/validate_models.py"),
    output:
        heldout=report(
            "results/evaluation/heldout.csv",
            caption="../report/heldout.rst",
            category="5 Evaluation",
        ),
        bootstrap="results/evaluation/bootstrap.csv",
    log:
        "results/logs/validate_models.log",
    benchmark:
        "results/benchmarks/validate_models.tsv"
    threads: 1
    resources:
        mem_mb=input_memory(floor_mb=2000, copies=16),
        runtime=60,
    params:
        models=study_model_settings(),
        guide_set_names=study_guide_set_names(),
        n_components=config["n_components"],
        validation=config["validation"],
        claims=config["claims"],
    script:
        "../scripts/validate_models.py"


rule check_claims:
    input:
        unpack(optional_truth_input),
        metrics="results/evaluation/metrics.csv",
        heldout="results/evaluation/heldout.csv",
        bootstrap="results/evaluation/bootstrap.csv",
        frames="results/aligned/frames.npz",
        plain_model="results/models/plain-linear.json",
        guided_model="results/models/guided-linear.json",
        library=library("../scripts/check_claims.py"),
    output:
        claims=report(
            "results/evaluation/claims.csv",
            caption="../report/claims.rst",
            category="5 Evaluation",
        ),
    log:
        "results/logs/check_claims.log",
    threads: 1
    resources:
        mem_mb=input_memory(floor_mb=500, copies=16),
        runtime=5,
    params:
        claims=config["claims"],
    script:
        "../scripts/check_claims.py"


rule compare_ground_truth:
    input:
        unpack(truth_input),
        frames="results/aligned/frames.npz",
        models=model_files(),
        library=library("../scripts/compare_ground_truth.py"),
    output:
        ground_truth=report(
            "results/evaluation/ground_truth.csv",
            caption="../report/ground_truth.rst",
            category="5 Evaluation",
        ),
    log:
        "results/logs/compare_ground_truth.log",
    threads: 1
    resources:
        mem_mb=input_memory(floor_mb=1000, copies=16),
        runtime=10,
    params:
        models=MODELS,
    script:
        "../scripts/compare_ground_truth.py"
