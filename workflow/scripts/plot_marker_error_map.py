"""Per-marker error map of one model at its full number of components.

In: input.frames (aligned frames file), input.model (model file).
Out: output.png, output.svg, output.table (CSV: marker, mean_error_mm, rms_error_mm).
"""

from gnome import Model
from gnome.evaluate import marker_errors
from gnome.figures.marker_error import plot_marker_error_map
from gnome.figures.style import save_figure
from gnome.files import log_to, write_csv
from gnome.frames import Frames

log_to(snakemake.log[0])
frames = Frames.load(snakemake.input.frames)
model = Model.load(snakemake.input.model)
coords = frames.coords
table = marker_errors(model, coords, frames.markers.tolist())
write_csv(table, snakemake.output.table)
figure = plot_marker_error_map(
    coords.mean(axis=0),
    table["mean_error_mm"].to_numpy(),
    frames.markers.tolist(),
    title=f"{snakemake.wildcards.model}: mean error per marker, {len(model.directions_)} components",
)
save_figure(figure, snakemake.output.png, snakemake.output.svg)
