"""The audit a reviewer reads, from the notebook Snakemake executed.

In: input.executed (the executed audit notebook, saved by rule audit_study).
Out: output.notebook (the same notebook without execution times and without the job's paths in
Snakemake's preamble cell, so reruns give the same bytes), output.html (it as one HTML page that
needs no network).
"""

import nbformat

from gnome.audit import clean_notebook, notebook_errors, notebook_html
from gnome.files import log_to, write_text

log = log_to(snakemake.log[0])
executed = nbformat.read(snakemake.input.executed, as_version=4)
errors = notebook_errors(executed)
if errors:
    raise ValueError(f"{snakemake.input.executed}: the audit notebook has errors: {'; '.join(errors)}")
notebook = clean_notebook(executed)
write_text(nbformat.writes(notebook) + "\n", snakemake.output.notebook)
write_text(notebook_html(notebook, title="gnoME audit"), snakemake.output.html)
log.info("audit: %d cells", len(notebook.cells))
