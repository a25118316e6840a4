# The aligned frames and each model's scores in files MATLAB, Octave and R read natively.


localrules:
    export_frames,
    export_scores,


rule export_frames:
    input:
        frames="results/aligned/frames.npz",
        library=library("../scripts/export_frames.py"),
    output:
        mat="results/aligned/frames.mat",
    log:
        "results/logs/export_frames.log",
    threads: 1
    resources:
        mem_mb=input_memory(floor_mb=1000, copies=16),
        runtime=5,
    script:
        "../scripts/export_frames.py"


rule export_scores:
    input:
        frames="results/aligned/frames.npz",
        model="results/models/{model}.json",
        library=library("../scripts/export_scores.py"),
    output:
        scores="results/scores/{model}.csv",
    log:
        "results/logs/export_scores/{model}.log",
    threads: 1
    resources:
        mem_mb=input_memory(floor_mb=1000, copies=16),
        runtime=5,
    script:
        "../scripts/export_scores.py"
