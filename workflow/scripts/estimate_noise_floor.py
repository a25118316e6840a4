"""Estimate the measurement noise: the floor below which a reconstruction fits noise.

In: input.frames (aligned frames file, with the head fit's residual per frame).
Out: output.noise (CSV: method, noise_sd_mm, marker_noise_mm, n_values, meaning).
"""

from gnome.evaluate import estimate_noise
from gnome.files import log_to, write_csv
from gnome.frames import Frames

log_to(snakemake.log[0])
write_csv(estimate_noise(Frames.load(snakemake.input.frames)), snakemake.output.noise)
