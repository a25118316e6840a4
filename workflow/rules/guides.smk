# Guides that choose themselves: an automatic order of candidate marker groups,
# and markers suggested by the data; the sheets of each step of a guided model.


localrules:
    plot_inspection,


rule order_guides:
    input:
        frames="results/aligned/frames.npz",
        selection="results/clean/selection.csv",
        library=library("../scripts/order_guides.py"),
    output:
        order=report(
            "results/guides/order.csv",
            caption="../report/guide_order.rst",
            category="4 Models",
        ),
        shares="results/guides/order_shares.csv",
        guide_set="results/guides/ordered.yaml",
    log:
        "results/logs/order_guides.log",
    threads: 1
    resources:
        mem_mb=input_memory(floor_mb=1000, copies=16),
        runtime=15,
    params:
        candidates=config["guide_candidates"],
        n_components=config["n_components"],
        hand_made=hand_made_order(),
    script:
        "../scripts/order_guides.py"


rule suggest_guides:
    input:
        frames="results/aligned/frames.npz",
        library=library("../scripts/suggest_guides.py"),
    output:
        table=report(
            "results/guides/suggested.csv",
            caption="../report/guide_suggestion.rst",
            category="4 Models",
        ),
        guide_set="results/guides/suggested.yaml",
    log:
        "results/logs/suggest_guides.log",
    threads: 1
    resources:
        mem_mb=input_memory(floor_mb=1000, copies=16),
        runtime=10,
    params:
        n_groups=config["n_components"],
        exclude=config["alignment"]["reference_markers"],
    script:
        "../scripts/suggest_guides.py"


# The paper's manual guide choice made inspectable: per guide set of a guided model, one sheet
# per step (the plain first component of the residual and every candidate's share).
rule plot_inspection:
    input:
        unpack(mesh_input),
        frames="results/aligned/frames.npz",
        selection="results/clean/selection.csv",
        model=inspected_model_file,
        library=library("../scripts/plot_inspection.py"),
    output:
        sheets=[
            report(
                f"results/guides/inspection/{{guide_set}}/step-{k}.png",
                caption="../report/guide_inspection.rst",
                category="4 Models",
                subcategory="guide inspection: {guide_set}",
                labels={"guide set": "{guide_set}", "step": str(k)},
            )
            for k in INSPECTION_STEPS
        ],
        vectors=[
            f"results/guides/inspection/{{guide_set}}/step-{k}.svg"
            for k in INSPECTION_STEPS
        ],
        table=report(
            "results/guides/inspection/{guide_set}/candidates.csv",
            caption="../report/guide_inspection_table.rst",
            category="4 Models",
            subcategory="guide inspection: {guide_set}",
            labels={"guide set": "{guide_set}", "step": "all (table)"},
        ),
    log:
        "results/logs/plot_inspection/{guide_set}.log",
    benchmark:
        "results/benchmarks/plot_inspection/{guide_set}.tsv"
    threads: 1
    resources:
        mem_mb=input_memory(floor_mb=1000, copies=16),
        runtime=15,
    params:
        guide_set=inspected_guide_set,
        model=inspected_model,
        candidates=config["guide_candidates"],
        mesh_triangles=config["figures"]["mesh_triangles"],
    script:
        "../scripts/plot_inspection.py"
