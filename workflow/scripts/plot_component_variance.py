"""Variance of components 5 and 6 of each model (the paper's Figure 5).

In: input.metrics (metrics CSV of all models), params.components.
Out: output.png, output.svg.
"""

from gnome.figures.style import save_figure
from gnome.figures.variance import plot_component_variance
from gnome.files import log_to, read_table

log_to(snakemake.log[0])
figure = plot_component_variance(read_table(snakemake.input.metrics), components=tuple(snakemake.params.components))
save_figure(figure, snakemake.output.png, snakemake.output.svg)
