"""Extreme positions of a guided model's first components (the paper's Figure 3).

In: input.model (model file), params.components (how many components to draw), input.mesh (a
triangle file, when config names one) or params.mesh_triangles (triangles by marker names, or None),
params.reference_markers and params.alignment_method (the origin of the head-centred axes),
params.labels (name the markers).
Out: output.png, output.svg.
"""

from gnome import Model
from gnome.figures.extremes import plot_extremes
from gnome.figures.style import save_figure
from gnome.files import log_to
from gnome.mesh import model_triangles
from gnome.specs import extreme_positions

log = log_to(snakemake.log[0])
params = snakemake.params
model = Model.load(snakemake.input.model)
neutral, extremes = extreme_positions(
    model, model.n_vars_ // model.n_dims_, components=params.components, n_dims=model.n_dims_
)
# The mesh from config, or one linking neighbours on the frontal view (x, z) or the plane of 2-D
# data: the one the model's animations and explorer page draw. The profile is triangulated in its
# own plane by plot_extremes.
triangles = model_triangles(model, snakemake.input.get("mesh", params.mesh_triangles))
figure = plot_extremes(
    neutral,
    extremes,
    triangles,
    title=f"{snakemake.wildcards.model}: extreme positions",
    markers=model.markers_,
    reference_markers=params.reference_markers,
    alignment_method=params.alignment_method,
    labels=params.labels,
)
save_figure(figure, snakemake.output.png, snakemake.output.svg)
log.info("drew %d components of %s", len(extremes), snakemake.wildcards.model)
