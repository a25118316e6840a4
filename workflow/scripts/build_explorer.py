"""The explorer page of one model: decodes the model in the browser, plays encoded utterances.

In: input.model (model file), input.frames (aligned frames file, the data the model was fitted
on: their utterances are encoded for the play button), params.max_frames (at most this many
frames of trajectories are embedded, whole utterances), input.mesh (a triangle file, when config
names one) or params.mesh_triangles (triangles by marker names, or None for the neutral face's).
Out: output.page (self-contained HTML, no network or server needed).
"""

from gnome.explorer import build_explorer
from gnome.files import log_to, write_text
from gnome.frames import Frames

log = log_to(snakemake.log[0])
page = build_explorer(
    snakemake.input.model,
    Frames.load(snakemake.input.frames),
    max_frames=snakemake.params.max_frames,
    mesh=snakemake.input.get("mesh", snakemake.params.mesh_triangles),
)
write_text(page, snakemake.output.page)
log.info("wrote %s (%d characters)", snakemake.output.page, len(page))
