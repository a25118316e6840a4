# Guides that choose themselves: an automatic order of candidate marker groups,
# and markers suggested by the data.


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
