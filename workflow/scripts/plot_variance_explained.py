"""Cumulative variance explained against the number of components (the paper's Figure 4).

In: input.metrics (metrics CSV of all models).
Out: output.png, output.svg.
"""

from gnome.figures.style import save_figure
from gnome.figures.variance import plot_cumulative_variance
from gnome.files import log_to, read_table

log_to(snakemake.log[0])
figure = plot_cumulative_variance(read_table(snakemake.input.metrics))
save_figure(figure, snakemake.output.png, snakemake.output.svg)
