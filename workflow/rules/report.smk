# Figures of the study, and the HTML report that gathers them.


localrules:
    plot_extremes,
    plot_variance_explained,
    plot_component_variance,
    plot_relative_variance,
    plot_marker_error,
    plot_marker_error_map,


report: "../report/workflow.rst"


rule plot_extremes:
    input:
        unpack(mesh_input),
        model="results/models/{model}.json",
        library=library("../scripts/plot_extremes.py"),
    output:
        png=report(
            "results/figures/fig3_extremes/{model}.png",
            caption="../report/fig3_extremes.rst",
            category="4 Models",
            subcategory="{model}",
        ),
        svg="results/figures/fig3_extremes/{model}.svg",
    log:
        "results/logs/plot_extremes/{model}.log",
    threads: 1
    resources:
        mem_mb=input_memory(floor_mb=1000, copies=16),
        runtime=5,
    params:
        components=config["figures"]["extreme_components"],
        mesh_triangles=config["figures"]["mesh_triangles"],
        reference_markers=config["alignment"]["reference_markers"],
        alignment_method=config["alignment"]["method"],
        labels=config["figures"]["extreme_labels"],
    script:
        "../scripts/plot_extremes.py"


rule plot_variance_explained:
    input:
        metrics="results/evaluation/metrics.csv",
        library=library("../scripts/plot_variance_explained.py"),
    output:
        png=report(
            figure("fig4_variance_explained")["png"],
            caption="../report/fig4_variance_explained.rst",
            category="5 Evaluation",
        ),
        svg=figure("fig4_variance_explained")["svg"],
    log:
        "results/logs/plot_variance_explained.log",
    threads: 1
    resources:
        mem_mb=input_memory(floor_mb=1000, copies=16),
        runtime=5,
    script:
        "../scripts/plot_variance_explained.py"


rule plot_component_variance:
    input:
        metrics="results/evaluation/metrics.csv",
        library=library("../scripts/plot_component_variance.py"),
    output:
        png=report(
            figure("fig5_component_variance")["png"],
            caption="../report/fig5_component_variance.rst",
            category="5 Evaluation",
        ),
        svg=figure("fig5_component_variance")["svg"],
    log:
        "results/logs/plot_component_variance.log",
    threads: 1
    resources:
        mem_mb=input_memory(floor_mb=1000, copies=16),
        runtime=5,
    params:
        components=fig5_components(),
    script:
        "../scripts/plot_component_variance.py"


rule plot_relative_variance:
    input:
        metrics="results/evaluation/metrics.csv",
        library=library("../scripts/plot_relative_variance.py"),
    output:
        png=report(
            figure("fig6_relative_variance")["png"],
            caption="../report/fig6_relative_variance.rst",
            category="5 Evaluation",
        ),
        svg=figure("fig6_relative_variance")["svg"],
    log:
        "results/logs/plot_relative_variance.log",
    threads: 1
    resources:
        mem_mb=input_memory(floor_mb=1000, copies=16),
        runtime=5,
    script:
        "../scripts/plot_relative_variance.py"


rule plot_marker_error:
    input:
        metrics="results/evaluation/metrics.csv",
        noise="results/evaluation/noise_floor.csv",
        library=library("../scripts/plot_marker_error.py"),
    output:
        png=report(
            figure("fig7_marker_error")["png"],
            caption="../report/fig7_marker_error.rst",
            category="5 Evaluation",
        ),
        svg=figure("fig7_marker_error")["svg"],
    log:
        "results/logs/plot_marker_error.log",
    threads: 1
    resources:
        mem_mb=input_memory(floor_mb=1000, copies=16),
        runtime=5,
    script:
        "../scripts/plot_marker_error.py"


rule plot_marker_error_map:
    input:
        frames="results/aligned/frames.npz",
        model="results/models/{model}.json",
        library=library("../scripts/plot_marker_error_map.py"),
    output:
        png=report(
            "results/figures/marker_error_map/{model}.png",
            caption="../report/marker_error_map.rst",
            category="5 Evaluation",
            subcategory="{model}",
        ),
        svg="results/figures/marker_error_map/{model}.svg",
        table="results/evaluation/marker_error/{model}.csv",
    log:
        "results/logs/plot_marker_error_map/{model}.log",
    threads: 1
    resources:
        mem_mb=input_memory(floor_mb=1000, copies=16),
        runtime=5,
    script:
        "../scripts/plot_marker_error_map.py"
