# Every component of every model moved from its minimum to its maximum training score and
# back: as a GIF, and as C3D and TRC recordings that play in Mokka, Blender or Vicon tools.


localrules:
    animate_component,


rule animate_component:
    input:
        unpack(mesh_input),
        model="results/models/{model}.json",
        library=library("../scripts/animate_component.py"),
    output:
        gif="results/animations/{model}/{component}.gif",
        c3d="results/animations/{model}/{component}.c3d",
        trc="results/animations/{model}/{component}.trc",
    log:
        "results/logs/animate_component/{model}/{component}.log",
    wildcard_constraints:
        component="[0-9]+(-[a-z0-9]+)*",
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    params:
        mesh_triangles=config["figures"]["mesh_triangles"],
    script:
        "../scripts/animate_component.py"
