"""Relative variance of each component: its share of the then remaining variance (the paper's Figure 6).

In: input.metrics (metrics CSV of all models).
Out: output.png, output.svg.
"""

from gnome.figures.style import save_figure
from gnome.figures.variance import plot_relative_variance
from gnome.files import log_to, read_table

log_to(snakemake.log[0])
figure = plot_relative_variance(read_table(snakemake.input.metrics))
save_figure(figure, snakemake.output.png, snakemake.output.svg)
