"""Mean Euclidean marker error against the number of components (the paper's Figure 7), with the noise floor.

In: input.metrics (metrics CSV of all models), input.noise (noise floor estimates).
Out: output.png, output.svg.
"""

from gnome.evaluate import noise_floor_mm
from gnome.figures.marker_error import plot_marker_error
from gnome.figures.style import save_figure
from gnome.files import log_to, read_table

log_to(snakemake.log[0])
figure = plot_marker_error(
    read_table(snakemake.input.metrics), noise_floor_mm=noise_floor_mm(read_table(snakemake.input.noise))
)
save_figure(figure, snakemake.output.png, snakemake.output.svg)
