"""Suggest guide markers from the data, as a table and a guide set to copy into config.

In: input.frames (aligned frames file), params.n_groups, params.exclude (head reference markers).
Out: output.table (CSV: rank, markers, score, explained), output.guide_set (YAML snippet).
"""

from gnome.files import log_to, write_csv, write_text
from gnome.frames import Frames
from gnome.guides import suggest_guides, suggestion_to_yaml

log_to(snakemake.log[0])
frames = Frames.load(snakemake.input.frames)
table = suggest_guides(
    frames.coords, frames.markers.tolist(), n_groups=snakemake.params.n_groups,
    exclude=snakemake.params.exclude,
)
write_csv(table, snakemake.output.table)
write_text(suggestion_to_yaml(table), snakemake.output.guide_set)
