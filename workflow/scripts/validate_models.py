"""Held-out measures of the study's four models, and bootstrap intervals of the claims.

In: input.frames (aligned frames file), params.models (degree and guide set of each model),
params.guide_set_names (how messages name each guided model's guide set),
params.n_components, params.validation (fold scheme, bootstrap resamples, seed),
params.components, params.tolerance, params.relative_threshold (as for the claims).
Out: output.heldout (CSV: model, fold, components, held-out measures; fold "pooled"
pools the folds), output.bootstrap (CSV: per claim, its margin and percentile interval).
"""

import pandas as pd
from threadpoolctl import threadpool_limits

from gnome.files import load_frames, log_to, write_csv
from gnome.study import heldout_measures, make_folds
from gnome.validation import bootstrap_claims

log = log_to(snakemake.log[0])
frames = load_frames(snakemake.input.frames)
params = snakemake.params
validation = params.validation
markers = frames["markers"].tolist()
folds = make_folds(frames["utterance"], scheme=validation["scheme"], k=validation["k"], seed=validation["seed"])
# Many small fits: one BLAS thread each is faster than two competing ones.
with threadpool_limits(limits=snakemake.threads):
    tables = [
        heldout_measures(
            frames["coords"], markers, frames["utterance"], name=name, folds=folds,
            n_components=params.n_components, guide_set_name=params.guide_set_names.get(name, "guide set"),
            **settings,
        )
        for name, settings in params.models.items()
    ]
    write_csv(pd.concat(tables, ignore_index=True), snakemake.output.heldout)
    bootstrap = bootstrap_claims(
        frames["coords"], markers, frames["utterance"], models=params.models,
        n_boot=validation["bootstrap"], seed=validation["seed"], components=params.components,
        tolerance=params.tolerance, relative_threshold=params.relative_threshold,
    )
write_csv(bootstrap, snakemake.output.bootstrap)
log.info("%d folds (%s), %d bootstrap resamples", len(folds), validation["scheme"], validation["bootstrap"])
