# The guide designer: one self-contained page to design a guide set step by step in the browser.
from gnome.designer import DEFAULT_DEGREE, MAX_COORDINATES, MAX_VALUES


localrules:
    build_designer,


rule build_designer:
    input:
        unpack(mesh_input),
        frames="results/aligned/frames.npz",
        library=library("../scripts/build_designer.py"),
    output:
        page=report(
            "results/designer/index.html",
            caption="../report/designer.rst",
            category="7 Explorer",
            subcategory="guide designer",
        ),
    log:
        "results/logs/build_designer/build_designer.log",
    threads: 1
    resources:
        mem_mb=input_memory(floor_mb=1000, copies=16),
        runtime=10,
    params:
        guide_sets=config["guide_sets"],
        mesh_triangles=config["figures"]["mesh_triangles"],
        degree=DEFAULT_DEGREE,
        max_values=MAX_VALUES,
        max_coordinates=MAX_COORDINATES,
    script:
        "../scripts/build_designer.py"
