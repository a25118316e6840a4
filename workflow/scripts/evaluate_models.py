"""Measures of every model for 1..n_components components.

In: input.frames (aligned frames file), input.models (model files, in params.models order).
Out: output.metrics (CSV: model, components, variance_explained, component_variance,
relative_variance, mean_marker_error_mm, rms_error_mm, reconstruction_variance_explained,
coordinate_rms_error_mm, velocity_error_mm_s).
"""

import pandas as pd

from gnome import Model
from gnome.evaluate import model_metrics
from gnome.files import log_to, write_csv
from gnome.frames import Frames

log = log_to(snakemake.log[0])
frames = Frames.load(snakemake.input.frames)
rate = frames.rate_hz
tables = [
    model_metrics(Model.load(path), frames.coords, name=name, utterance=frames.utterance, rate_hz=rate)
    for name, path in zip(snakemake.params.models, snakemake.input.models)
]
write_csv(pd.concat(tables, ignore_index=True), snakemake.output.metrics)
