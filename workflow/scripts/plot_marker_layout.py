"""The marker layout (the paper's Figure 1): mean aligned position of every marker.

In: input.frames (aligned frames file), params.reference_markers.
Out: output.png, output.svg.
"""

from gnome.figures.layout import plot_marker_layout
from gnome.figures.style import save_figure
from gnome.files import log_to
from gnome.frames import Frames

log_to(snakemake.log[0])
frames = Frames.load(snakemake.input.frames)
figure = plot_marker_layout(
    frames.coords.mean(axis=0), frames.markers.tolist(), snakemake.params.reference_markers
)
save_figure(figure, snakemake.output.png, snakemake.output.svg)
