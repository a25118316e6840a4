# The recordings as they are, before any work. Every marker and utterance the config names
# is checked against them when the workflow starts (a dry run too), from the table
# check_session writes, or from the recordings themselves when that table is not current.


check_session_at_start()


# A quick read beside Snakemake, like the other checks: no cluster submission for it.
localrules:
    check_session,


rule check_session:
    input:
        unpack(intervals_input),
        recordings=recording_files(),
        library=library("../scripts/check_session.py"),
    output:
        recordings=SESSION_TABLE,
        reading=SESSION_READING,
    log:
        "results/logs/check_session.log",
    threads: 1
    resources:
        mem_mb=recording_memory(floor_mb=1000, work_copies=1),
        runtime=10,
    params:
        reading=reading_options(),
        axes=config["corpus"]["axes"],
        checked=checked_config(),
        made_with=session_reading(),
    script:
        "../scripts/check_session.py"
