"""Gather the sweep: one row per combination and number of components, every metric.

In: input.metrics (one CSV per combination, in the order of params.combinations).
Out: output.summary (CSV: alignment, guide_set, degree, components, in-sample and held-out metrics).
"""

from gnome.evaluate import combine_sweep
from gnome.files import log_to, read_table, write_csv

log_to(snakemake.log[0])
tables = [read_table(path) for path in snakemake.input.metrics]
write_csv(combine_sweep(tables, snakemake.params.combinations), snakemake.output.summary)
