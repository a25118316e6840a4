"""Relative variance of each component: its share of the then remaining variance (the paper's Figure 6).

In: input.metrics (metrics CSV of all models).
Out: output.png, output.svg.
"""

from gnome.files import log_to, read_table
from gnome.plots import plot_relative_variance, save_figure

log_to(snakemake.log[0])
figure = plot_relative_variance(read_table(snakemake.input.metrics))
save_figure(figure, snakemake.output.png, snakemake.output.svg)
