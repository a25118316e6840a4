"""Correlate every model's component scores with the true articulators.

In: input.truth (CSV: utterance, frame, one column per articulator), input.frames,
input.models (in params.models order).
Out: output.ground_truth (CSV: model, component, component_name, articulator, r, best).
"""

import pandas as pd

from gnome import Model
from gnome.evaluate import match_truth, truth_correlations
from gnome.files import log_to, read_table, write_csv
from gnome.frames import Frames

log = log_to(snakemake.log[0])
frames = Frames.load(snakemake.input.frames)
truth, articulators = match_truth(
    read_table(snakemake.input.truth), frames.utterance, frames.frame, source=snakemake.input.truth
)
X = frames.coords.reshape(frames.coords.shape[0], -1)
tables = []
for name, path in zip(snakemake.params.models, snakemake.input.models):
    model = Model.load(path)
    scores = model.transform(X)
    tables.append(truth_correlations(scores, truth, articulators, model=name, component_names=model.component_names_))
write_csv(pd.concat(tables, ignore_index=True), snakemake.output.ground_truth)
