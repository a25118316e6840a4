"""Fit one combination of the sweep and measure it in sample and held out.

In: input.frames (aligned frames of the combination's alignment method), params.guide_set
(None for the plain model), params.n_components, params.validation (fold scheme),
params.max_gap; the degree from the wildcards.
Out: output.model (model file), output.metrics (CSV: per number of components, the
in-sample measures and the pooled held-out ones, heldout_*).
"""

from gnome.files import log_to, write_csv
from gnome.folds import make_folds
from gnome.frames import Frames
from gnome.specs import save_study_model
from gnome.validation import evaluate_combination

log = log_to(snakemake.log[0])
frames = Frames.load(snakemake.input.frames)
params = snakemake.params
wildcards = snakemake.wildcards
validation = params.validation
folds = make_folds(frames.utterance, scheme=validation["scheme"], k=validation["k"], seed=validation["seed"])
name = f"{wildcards.alignment}/{wildcards.guide_set}/degree{wildcards.degree}"
model, axes, table, _ = evaluate_combination(
    frames.coords,
    frames.markers.tolist(),
    frames.utterance,
    degree=int(wildcards.degree),
    n_components=params.n_components,
    guide_set=params.guide_set,
    folds=folds,
    name=name,
)
save_study_model(
    model,
    snakemake.output.model,
    frames=frames,
    guide_axes=axes,
    name=name,
    guide_set_name=None if params.guide_set is None else wildcards.guide_set,
    max_gap=params.max_gap,
)
write_csv(table.drop(columns="model"), snakemake.output.metrics)
log.info("%d folds (%s); held-out variance explained %s", len(folds), validation["scheme"],
         ", ".join(f"{v:.4f}" for v in table["heldout_variance_explained"]))
