"""Read the recordings, check every marker and utterance the config names against them, and
say what each file holds.

In: input.recordings (recording files of one session), input.intervals (the CSV of intervals
that cuts them into utterances, when config names one) or input.textgrids (the recordings'
Praat TextGrids, found by read_session from the pattern in params.reading), params.reading (format, reader
options, segments), params.axes (config corpus.axes), params.checked (the config sections
that name markers and utterances: alignment, cleaning, guide_sets, guide_candidates, figures),
params.made_with (the files and reading options, as JSON holds them).
Out: output.recordings (CSV, one row per utterance: file, utterance, n_frames, rate_hz,
n_dims, markers joined by spaces), output.reading (JSON: params.made_with, so that the
workflow knows at start whether the table is current). Fails with one line per problem when
the config names a marker or utterance the recordings lack.
"""

import json

from gnome.config import check_recordings, markers_from_cell, recordings_table
from gnome.files import log_to, write_csv, write_text
from gnome.reading import read_configured_session

log = log_to(snakemake.log[0])
reading = snakemake.params.reading
recordings = read_configured_session(
    snakemake.input.recordings,
    reading,
    intervals=snakemake.input.get("intervals"),
    axes=snakemake.params.axes,
)
table = recordings_table(recordings)
problems = check_recordings(snakemake.params.checked, table)
if problems:
    for line in problems:
        log.error("%s", line)
    # One line per problem, and no traceback: the config is wrong, not the code.
    raise SystemExit("\n".join(problems))
write_csv(table, snakemake.output.recordings)
write_text(json.dumps(snakemake.params.made_with, indent=1, sort_keys=True) + "\n", snakemake.output.reading)
log.info(
    "%d files, %d utterances, %d frames; markers: %s",
    table["file"].nunique(),
    len(table),
    int(table["n_frames"].sum()),
    " ".join(dict.fromkeys(m for cell in table["markers"] for m in markers_from_cell(cell))),
)
