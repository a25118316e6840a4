"""The guide designer page of the session: design a guide set step by step in the browser.

In: input.frames (aligned frames file: the data the models are fitted on), input.mesh (a
triangle file, when config names one) or params.mesh_triangles (triangles by marker names, or
None for the mean face's), params.guide_sets (config's guide sets, offered for replay),
params.degree (the degree a design starts with), params.max_values and params.max_coordinates
(above them the page holds no data and shows how to design with the Python API).
Out: output.page (self-contained HTML, no network or server needed).
"""

from gnome.designer import build_designer
from gnome.files import log_to, write_text
from gnome.frames import Frames

log = log_to(snakemake.log[0])
params = snakemake.params
page = build_designer(
    Frames.load(snakemake.input.frames),
    guide_sets=params.guide_sets,
    mesh=snakemake.input.get("mesh", params.mesh_triangles),
    degree=params.degree,
    max_values=params.max_values,
    max_coordinates=params.max_coordinates,
)
write_text(page, snakemake.output.page)
log.info("wrote %s (%d characters)", snakemake.output.page, len(page))
