# The models: components found one at a time on the residual.


rule fit_model:
    input:
        frames="results/aligned/frames.npz",
        selection="results/clean/selection.csv",
        library=library("../scripts/fit_model.py"),
    output:
        model="results/models/{model}.json",
    log:
        "results/logs/fit_model/{model}.log",
    benchmark:
        "results/benchmarks/fit_model/{model}.tsv"
    threads: 1
    resources:
        mem_mb=input_memory(floor_mb=1000, copies=16),
        runtime=15,
    params:
        degree=model_degree,
        guide_set_name=model_guide_set_name,
        guide_set=model_guide_set,
        n_components=config["n_components"],
        max_gap=config["cleaning"]["max_gap_frames"],
    script:
        "../scripts/fit_model.py"
