"""Extreme positions of a guided model's first components (the paper's Figure 3).

In: input.model (model file), params.components (how many components to draw), input.mesh (a
triangle file, when config names one) or params.mesh_triangles (triangles by marker names, or None).
Out: output.png, output.svg.
"""

from gnome import Model
from gnome.figures.extremes import plot_extremes
from gnome.figures.style import save_figure
from gnome.files import log_to
from gnome.mesh import model_triangles
from gnome.specs import extreme_positions

log_to(snakemake.log[0])
model = Model.load(snakemake.input.model)
neutral, extremes = extreme_positions(
    model, model.n_vars_ // model.n_dims_, components=snakemake.params.components, n_dims=model.n_dims_
)
# The mesh from config, or one linking neighbours on the frontal view (x, z) or the plane of 2-D
# data: the one the model's animations and explorer page draw.
triangles = model_triangles(model, snakemake.input.get("mesh", snakemake.params.mesh_triangles))
figure = plot_extremes(neutral, extremes, triangles, title=f"{snakemake.wildcards.model}: extreme positions")
save_figure(figure, snakemake.output.png, snakemake.output.svg)
