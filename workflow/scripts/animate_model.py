"""Every component of one model moved from its minimum to its maximum training score and back.

In: input.model (model file), input.mesh (a triangle file, when config names one) or
params.mesh_triangles (triangles by marker names, or None to triangulate the neutral face).
Out: output.folder, holding for each component k its slug.gif (the animation: frontal and
profile views, or one midsagittal panel), slug.c3d and slug.trc (the same frames as marker
recordings, the model's marker names), the slug being gnome.animate.component_slug's (e.g.
1-jaw-open-close).
"""

from pathlib import Path

from gnome import Model
from gnome.animate import model_animations, write_gif
from gnome.files import log_to
from gnome.io import write_c3d, write_trc

log = log_to(snakemake.log[0])
model = Model.load(snakemake.input.model)
folder = Path(snakemake.output.folder)
folder.mkdir(parents=True, exist_ok=True)
mesh = snakemake.input.get("mesh", snakemake.params.mesh_triangles)
for animation in model_animations(model, name=snakemake.wildcards.model, triangles=mesh):
    write_gif(folder / f"{animation.slug}.gif", animation.images)
    write_c3d(folder / f"{animation.slug}.c3d", animation.recording)
    write_trc(folder / f"{animation.slug}.trc", animation.recording)
    sweep = animation.sweep
    log.info("%s: %d frames, scores %.4g to %.4g, %d triangles", animation.title, sweep.n_frames,
             sweep.scores.min(), sweep.scores.max(), animation.n_triangles)
