# The explorer: one self-contained HTML page per model that decodes it in the browser.
from gnome.explorer import DEFAULT_MAX_FRAMES


localrules:
    build_explorer,


rule build_explorer:
    input:
        unpack(mesh_input),
        model="results/models/{model}.json",
        frames="results/aligned/frames.npz",
        library=library("../scripts/build_explorer.py"),
    output:
        page=report(
            "results/explorer/{model}.html",
            caption="../report/explorer.rst",
            category="7 Explorer",
            subcategory="{model}",
        ),
    log:
        "results/logs/build_explorer/{model}.log",
    threads: 1
    resources:
        mem_mb=input_memory(floor_mb=1000, copies=16),
        runtime=10,
    params:
        max_frames=DEFAULT_MAX_FRAMES,
        mesh_triangles=config["figures"]["mesh_triangles"],
    script:
        "../scripts/build_explorer.py"
