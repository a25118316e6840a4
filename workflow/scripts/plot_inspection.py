"""The guide inspection sheets of one guide set: one figure per step of its guided model, and the numbers.

In: input.frames (aligned frames file), input.model (the model file of the guided model
inspected), input.selection (cleaning's selection.csv, to name a candidate marker it dropped),
input.mesh (a triangle file, when config names one) or params.mesh_triangles (triangles by marker
names, or None), params.guide_set (the guide set's components), params.candidates (config
guide_candidates), params.model (the inspected model's id).
Out: output.sheets (PNG per step, in step order), output.vectors (the same as SVG),
output.table (CSV: step, name, source, markers, axes, explained, explained_of_total, chosen_by_config).
"""

from gnome import Model
from gnome.figures.inspection import plot_inspection_step
from gnome.figures.style import save_figure
from gnome.files import log_to, read_table, write_csv
from gnome.frames import Frames
from gnome.inspection import inspect_guides
from gnome.mesh import model_triangles, neutral_face, profile_mesh
from gnome.selection import require_kept

log = log_to(snakemake.log[0])
params = snakemake.params
name = snakemake.wildcards.guide_set
frames = Frames.load(snakemake.input.frames)
model = Model.load(snakemake.input.model)
if params.candidates:
    require_kept(params.candidates, read_table(snakemake.input.selection), context="config guide_candidates")
inspection = inspect_guides(
    model, frames.coords, frames.markers.tolist(), params.guide_set, candidates=params.candidates,
    guide_set_name=name,
)
n_steps = len(inspection.steps)
if n_steps != len(snakemake.output.sheets):
    raise ValueError(
        f"guide set {name!r}: the model {params.model!r} has {n_steps} components, "
        f"the rule lists {len(snakemake.output.sheets)} sheets"
    )
# The meshes of Figure 3: the frontal one from config or the neutral face, the profile in its own plane.
triangles = model_triangles(model, snakemake.input.get("mesh", params.mesh_triangles))
profile_triangles = profile_mesh(neutral_face(model)) if model.n_dims_ == 3 else None
reference = [] if frames.reference_markers is None else frames.reference_markers.tolist()
title = f"guide set {name!r}: {params.model} (degree {inspection.degree})"
for step, png, svg in zip(inspection.steps, snakemake.output.sheets, snakemake.output.vectors):
    figure = plot_inspection_step(
        inspection.neutral, step.low, step.high, step.candidates, triangles, step=step.step, n_steps=n_steps,
        plain_share=step.plain_share, remaining=step.remaining, title=title,
        previous=[s.chosen for s in inspection.steps[: step.step - 1]], score_range=step.score_range,
        markers=inspection.markers, reference_markers=reference, alignment_method=frames.alignment_method,
        profile_triangles=profile_triangles,
    )
    save_figure(figure, png, svg)
    log.info("step %d: chose %s; plain component %.4f of the residual", step.step, step.chosen, step.plain_share)
write_csv(inspection.table(), snakemake.output.table)
