"""The scores of the aligned frames by one model, as a table.

In: input.frames (aligned frames file), input.model (the model file fitted on them).
Out: output.scores (CSV: utterance, frame (0-based within the utterance), time_s, then one
column per component named after it; see gnome.export.score_table).
"""

from gnome import Model
from gnome.export import score_table
from gnome.files import log_to, write_csv
from gnome.frames import Frames

log = log_to(snakemake.log[0])
table = score_table(
    Model.load(snakemake.input.model),
    Frames.load(snakemake.input.frames),
    source=snakemake.input.model,
    frames_source=snakemake.input.frames,
)
write_csv(table, snakemake.output.scores)
log.info("scores of %d frames on %d components", len(table), table.shape[1] - 3)
