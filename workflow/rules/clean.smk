# Gap filling and the choice of markers and utterances.


localrules:
    plot_availability,


rule clean_recordings:
    input:
        unpack(intervals_input),
        recordings=recording_files(),
        library=library("../scripts/clean_recordings.py"),
    output:
        frames="results/clean/frames.npz",
        availability=report(
            "results/clean/availability.csv",
            caption="../report/availability_table.rst",
            category="1 Data",
        ),
        filled="results/clean/filled.csv",
        spikes="results/clean/spikes.csv",
        lowpass="results/clean/lowpass.csv",
        selection=report(
            "results/clean/selection.csv",
            caption="../report/selection.rst",
            category="2 Cleaning",
        ),
    log:
        "results/logs/clean_recordings.log",
    benchmark:
        "results/benchmarks/clean_recordings.tsv"
    threads: 1
    resources:
        mem_mb=recording_memory(floor_mb=2000, work_copies=4),
        runtime=30,
    params:
        reading=reading_options(),
        axes=config["corpus"]["axes"],
        cleaning=cleaning_options(),
    script:
        "../scripts/clean_recordings.py"


rule plot_availability:
    input:
        availability="results/clean/availability.csv",
        selection="results/clean/selection.csv",
        library=library("../scripts/plot_availability.py"),
    output:
        png=report(
            figure("availability")["png"],
            caption="../report/availability.rst",
            category="1 Data",
        ),
        svg=figure("availability")["svg"],
    log:
        "results/logs/plot_availability.log",
    threads: 1
    resources:
        mem_mb=input_memory(floor_mb=1000, copies=16),
        runtime=5,
    script:
        "../scripts/plot_availability.py"
