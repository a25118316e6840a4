"""One component of a model moved from its minimum to its maximum training score and back.

In: input.model (model file), wildcards.component (the component's number and name, as
gnome.animate.component_slug makes it), input.mesh (a triangle file, when config names one) or
params.mesh_triangles (triangles by marker names, or None to triangulate the neutral face).
Out: output.gif (the animation: frontal and profile views, or one midsagittal panel),
output.c3d and output.trc (the same frames as marker recordings, the model's marker names).
"""

from gnome import Model
from gnome.animate import animation_images, component_slug, component_sweep, mesh_triangles, sweep_recording, write_gif
from gnome.files import log_to
from gnome.io import write_c3d, write_trc

log = log_to(snakemake.log[0])
model = Model.load(snakemake.input.model)
slugs = [component_slug(k, name) for k, name in enumerate(model.component_names_)]
if snakemake.wildcards.component not in slugs:
    raise ValueError(
        f"{snakemake.input.model}: no component {snakemake.wildcards.component!r} (components are: {', '.join(slugs)})"
    )
component = slugs.index(snakemake.wildcards.component)
sweep = component_sweep(model, component)
triangles = mesh_triangles(sweep.markers, sweep.neutral, snakemake.input.get("mesh", snakemake.params.mesh_triangles))
title = f"{snakemake.wildcards.model}: component {component + 1}, {sweep.name}"
write_gif(snakemake.output.gif, animation_images(sweep, triangles, title=title))
recording = sweep_recording(sweep, source=title)
write_c3d(snakemake.output.c3d, recording)
write_trc(snakemake.output.trc, recording)
log.info("%s: %d frames, scores %.4g to %.4g, %d triangles", title, sweep.n_frames, sweep.scores.min(),
         sweep.scores.max(), len(triangles))
