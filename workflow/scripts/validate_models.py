"""Held-out measures of the study's four models, and bootstrap intervals of the claims.

In: input.frames (aligned frames file), input.selection (cleaning's selection.csv, to name a
guide marker that it dropped), input.truth (optional: the true articulators of a simulated or
annotated session, for the bootstrap of Section 3.3's claim), params.models (degree and guide
set of each model), params.guide_set_names (how messages name each guided model's guide set),
params.n_components, params.validation (fold scheme, k, bootstrap resamples, seed),
params.claims (config claims:).
Out: output.heldout (CSV: model, fold, components, held-out measures, scheme, n_folds, note;
fold "pooled" pools the folds; the folds are as many as config's k allows on the utterances
cleaning kept, and none, with the reason in note, when the session cannot be split),
output.bootstrap (CSV: per claim, its margin, percentile interval and a note).
"""

from threadpoolctl import threadpool_limits

from gnome.evaluate import match_truth
from gnome.files import log_to, read_table, write_csv
from gnome.folds import plan_folds
from gnome.frames import Frames
from gnome.selection import require_kept
from gnome.validation import validate_session

log = log_to(snakemake.log[0])
frames = Frames.load(snakemake.input.frames)
params = snakemake.params
validation = params.validation
markers = frames.markers.tolist()
selection = read_table(snakemake.input.selection)
for name, settings in params.models.items():
    require_kept(
        settings["guide_set"], selection, n_components=params.n_components,
        context=params.guide_set_names.get(name, "guide set"),
    )
truth, truth_file = None, snakemake.input.get("truth")
if truth_file:
    matched, articulators = match_truth(read_table(truth_file), frames.utterance, frames.frame, source=truth_file)
    truth = matched[articulators]
plan = plan_folds(frames.utterance, scheme=validation["scheme"], k=validation["k"], seed=validation["seed"])
log.info("held-out evaluation: %s", plan.note)
# Many small fits: one BLAS thread each is faster than two competing ones.
with threadpool_limits(limits=snakemake.threads):
    heldout, bootstrap = validate_session(
        frames.coords, markers, frames.utterance, models=params.models, plan=plan,
        n_components=params.n_components, n_boot=validation["bootstrap"], seed=validation["seed"],
        claims=params.claims, truth=truth, guide_set_names=params.guide_set_names,
    )
write_csv(heldout, snakemake.output.heldout)
write_csv(bootstrap, snakemake.output.bootstrap)
log.info("bootstrap: %s", bootstrap["note"].iloc[0])
