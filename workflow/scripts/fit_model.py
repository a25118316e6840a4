"""Fit one model on the aligned frames and save it as a model file.

In: input.frames (aligned frames file, with the head reference it was aligned onto),
input.selection (cleaning's selection.csv: a guide marker it dropped is named with the
reason and the remedy before any fit), params.degree, params.guide_set (None for a plain
model) and its name, params.n_components, params.max_gap (gap filling, recorded for encoding new recordings).
Out: output.model (JSON model file, format gnome-model version 1).
"""

from gnome.files import log_to, read_table
from gnome.frames import Frames
from gnome.selection import require_kept
from gnome.specs import fit_study_model, save_study_model

log = log_to(snakemake.log[0])
frames = Frames.load(snakemake.input.frames)
params = snakemake.params
require_kept(
    params.guide_set,
    read_table(snakemake.input.selection),
    n_components=params.n_components,
    context=f"guide set {params.guide_set_name!r}",
)
model, axes = fit_study_model(
    frames.coords,
    frames.markers.tolist(),
    degree=params.degree,
    n_components=params.n_components,
    guide_set=params.guide_set,
    guide_set_name=f"guide set {params.guide_set_name!r}",
)
save_study_model(
    model,
    snakemake.output.model,
    frames=frames,
    guide_axes=axes,
    name=snakemake.wildcards.model,
    guide_set_name=params.guide_set_name,
    max_gap=params.max_gap,
)
log.info("variance explained: %s", ", ".join(f"{v:.4f}" for v in model.variance_explained_))
log.info("engine: %s (%s)", model.fit_solver_, ", ".join(model.fit_routes_))
