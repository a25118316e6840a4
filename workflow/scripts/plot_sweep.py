"""Figure of a sweep: metrics against components, one line per guide set, degree or alignment.

In: input.summary (sweep summary CSV), params.fixed (the varied dimension and the values of the others).
Out: output.png, output.svg.
"""

from gnome.figures.style import save_figure
from gnome.figures.sweep import plot_sweep
from gnome.files import log_to, read_table

log_to(snakemake.log[0])
fixed = dict(snakemake.params.fixed)
by = fixed.pop("by")
figure = plot_sweep(read_table(snakemake.input.summary), by=by, fixed=fixed)
save_figure(figure, snakemake.output.png, snakemake.output.svg)
