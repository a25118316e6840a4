"""Check each claim of the paper on the measured metrics, in sample and held out.

In: input.metrics (in-sample), input.heldout (per fold and pooled held-out measures, with how
the session was split), input.bootstrap (per claim, margin and percentile interval over
resampled utterances), params.components, params.tolerance, params.relative_threshold.
Out: output.claims (CSV: claim, statement, components, numbers, tolerance, holds,
heldout_numbers, heldout_holds, heldout_note, margin, margin_p2_5, margin_p97_5, share_holds,
bootstrap_n_boot, bootstrap_note; heldout_holds is "not possible" and heldout_numbers the
reason when the session cannot be split).
"""

from gnome.claims import heldout_claims, paper_claims
from gnome.files import log_to, read_table, write_csv

log = log_to(snakemake.log[0])
params = snakemake.params
options = dict(components=params.components, tolerance=params.tolerance, relative_threshold=params.relative_threshold)
claims = paper_claims(read_table(snakemake.input.metrics), **options)
claims = heldout_claims(
    claims, read_table(snakemake.input.heldout), read_table(snakemake.input.bootstrap), **options
)
write_csv(claims, snakemake.output.claims)
log.info("%d of %d claims hold in sample", int(claims["holds"].sum()), len(claims))
log.info("held out (%s): %s", claims["heldout_note"].iloc[0],
         ", ".join(f"{count} {value}" for value, count in claims["heldout_holds"].astype(str).value_counts().items()))
