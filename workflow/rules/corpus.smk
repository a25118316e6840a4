# The simulated speaker: one C3D file per utterance, and its true articulators.


rule simulate_corpus:
    input:
        library=library("../scripts/simulate_corpus.py"),
    output:
        recordings=expand(
            "results/corpus/recordings/{utterance}.c3d",
            utterance=simulated_utterances(),
        ),
        truth="results/corpus/truth.csv",
    log:
        "results/logs/simulate_corpus.log",
    benchmark:
        "results/benchmarks/simulate_corpus.tsv"
    threads: 1
    resources:
        mem_mb=input_memory(floor_mb=1000, copies=16),
        runtime=10,
    params:
        simulation=config["simulation"],
    script:
        "../scripts/simulate_corpus.py"
