# Every component of every model moved from its minimum to its maximum training score and
# back: as a GIF, and as C3D and TRC recordings that play in Mokka, Blender or Vicon tools.
# One job per model draws all its components: a job is mostly the start of Python and
# matplotlib, so one per component would spend most of its time starting.


localrules:
    animate_model,


rule animate_model:
    input:
        unpack(mesh_input),
        model="results/models/{model}.json",
        library=library("../scripts/animate_model.py"),
    output:
        # {component}.gif, .c3d and .trc for each component, named by gnome.animate.component_slug.
        folder=directory("results/animations/{model}"),
    log:
        "results/logs/animate_model/{model}.log",
    benchmark:
        "results/benchmarks/animate_model/{model}.tsv"
    threads: 1
    resources:
        mem_mb=input_memory(floor_mb=1000, copies=16),
        runtime=5,
    params:
        mesh_triangles=config["figures"]["mesh_triangles"],
    script:
        "../scripts/animate_model.py"
