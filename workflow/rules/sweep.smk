# Sweeps across guide sets, polynomial degrees and alignment methods: each
# combination is its own job, so adding a guide set runs only the jobs for it.


localrules:
    summarize_sweep,
    plot_sweep,
    sweep,


rule align_heads_sweep:
    input:
        frames="results/clean/frames.npz",
        library=library("../scripts/align_heads.py"),
    output:
        frames="results/sweep/{alignment}/aligned/frames.npz",
        residual="results/sweep/{alignment}/aligned/residual.csv",
        reference="results/sweep/{alignment}/aligned/reference.csv",
        flagged="results/sweep/{alignment}/aligned/flagged.csv",
    log:
        "results/logs/align_heads_sweep/{alignment}.log",
    threads: 1
    resources:
        mem_mb=input_memory(floor_mb=1000, copies=16),
        runtime=10,
    params:
        alignment=sweep_alignment,
    script:
        "../scripts/align_heads.py"


rule evaluate_sweep_model:
    input:
        frames="results/sweep/{alignment}/aligned/frames.npz",
        library=library("../scripts/evaluate_sweep_model.py"),
    output:
        model="results/sweep/{alignment}/{guide_set}/degree{degree}/model.json",
        metrics="results/sweep/{alignment}/{guide_set}/degree{degree}/metrics.csv",
    log:
        "results/logs/evaluate_sweep_model/{alignment}/{guide_set}/degree{degree}.log",
    benchmark:
        "results/benchmarks/evaluate_sweep_model/{alignment}/{guide_set}/degree{degree}.tsv"
    threads: 1
    resources:
        mem_mb=input_memory(floor_mb=1000, copies=16),
        runtime=15,
    params:
        guide_set=sweep_guide_set,
        n_components=config["n_components"],
        validation=config["validation"],
        max_gap=config["cleaning"]["max_gap_frames"],
    script:
        "../scripts/evaluate_sweep_model.py"


rule summarize_sweep:
    input:
        metrics=sweep_metric_files(),
        library=library("../scripts/summarize_sweep.py"),
    output:
        summary=report(
            "results/sweep/summary.csv",
            caption="../report/sweep_summary.rst",
            category="6 Sweeps",
        ),
    log:
        "results/logs/summarize_sweep.log",
    threads: 1
    resources:
        mem_mb=input_memory(floor_mb=500, copies=16),
        runtime=5,
    params:
        combinations=sweep_combinations(),
    script:
        "../scripts/summarize_sweep.py"


rule plot_sweep:
    input:
        summary="results/sweep/summary.csv",
        library=library("../scripts/plot_sweep.py"),
    output:
        png=report(
            "results/sweep/figures/{by}.png",
            caption="../report/sweep_figure.rst",
            category="6 Sweeps",
        ),
        svg="results/sweep/figures/{by}.svg",
    log:
        "results/logs/plot_sweep/{by}.log",
    threads: 1
    resources:
        mem_mb=input_memory(floor_mb=1000, copies=16),
        runtime=5,
    params:
        fixed=sweep_fixed,
    script:
        "../scripts/plot_sweep.py"


rule sweep:
    input:
        "results/sweep/summary.csv",
        expand("results/sweep/figures/{by}.{ext}", by=SWEEP_FIGURES, ext=["png", "svg"]),
