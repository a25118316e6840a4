"""Figure of the per-frame residual of the head reference markers after the rigid fit.

In: input.residual (CSV: utterance, frame, rms_mm), params.threshold_mm.
Out: output.png, output.svg.
"""

from gnome.figures.quality import plot_alignment_residual
from gnome.figures.style import save_figure
from gnome.files import log_to, read_table

log_to(snakemake.log[0])
figure = plot_alignment_residual(read_table(snakemake.input.residual), threshold_mm=snakemake.params.threshold_mm)
save_figure(figure, snakemake.output.png, snakemake.output.svg)
