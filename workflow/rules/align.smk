# Removal of rigid head motion by the head reference markers.


localrules:
    plot_alignment_residual,
    plot_marker_layout,


rule align_heads:
    input:
        frames="results/clean/frames.npz",
        library=library("../scripts/align_heads.py"),
    output:
        frames="results/aligned/frames.npz",
        residual="results/aligned/residual.csv",
        reference="results/aligned/reference.csv",
        flagged=report(
            "results/aligned/flagged.csv",
            caption="../report/flagged.rst",
            category="3 Head alignment",
        ),
    log:
        "results/logs/align_heads.log",
    benchmark:
        "results/benchmarks/align_heads.tsv"
    threads: 1
    resources:
        mem_mb=input_memory(floor_mb=1000, copies=16),
        runtime=10,
    params:
        alignment=config["alignment"],
    script:
        "../scripts/align_heads.py"


rule plot_alignment_residual:
    input:
        residual="results/aligned/residual.csv",
        library=library("../scripts/plot_alignment_residual.py"),
    output:
        png=report(
            figure("alignment_residual")["png"],
            caption="../report/alignment_residual.rst",
            category="3 Head alignment",
        ),
        svg=figure("alignment_residual")["svg"],
    log:
        "results/logs/plot_alignment_residual.log",
    threads: 1
    resources:
        mem_mb=input_memory(floor_mb=1000, copies=16),
        runtime=5,
    params:
        threshold_mm=config["alignment"]["residual_threshold_mm"],
    script:
        "../scripts/plot_alignment_residual.py"


rule plot_marker_layout:
    input:
        frames="results/aligned/frames.npz",
        library=library("../scripts/plot_marker_layout.py"),
    output:
        png=report(
            figure("fig1_marker_layout")["png"],
            caption="../report/fig1_marker_layout.rst",
            category="3 Head alignment",
        ),
        svg=figure("fig1_marker_layout")["svg"],
    log:
        "results/logs/plot_marker_layout.log",
    threads: 1
    resources:
        mem_mb=input_memory(floor_mb=1000, copies=16),
        runtime=5,
    params:
        reference_markers=config["alignment"]["reference_markers"],
    script:
        "../scripts/plot_marker_layout.py"
