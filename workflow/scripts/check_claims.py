"""Check each claim of the paper on the measured metrics, in sample and held out.

In: input.metrics (in-sample), input.heldout (per fold and pooled held-out measures, with how
the session was split), input.bootstrap (per claim, margin and percentile interval over
resampled utterances), input.frames and input.plain_model, input.guided_model (plain-linear
and guided-linear, for Section 3.3's correlations), input.truth (optional: the true
articulators), params.claims (config claims:).
Out: output.claims (CSV, one row per claim: claim, source, quote, statement, components,
checked_components, numbers, tolerance, tolerance_key, holds, fails_at, margin, margin_unit,
margin_definition, heldout_numbers, heldout_holds, heldout_fails_at, heldout_margin,
heldout_note, margin_p2_5, margin_p97_5, share_holds, bootstrap_n_boot, bootstrap_note;
holds and heldout_holds are "not possible" with the reason in numbers or heldout_numbers
when a claim cannot be checked).
"""

from gnome import Model
from gnome.claim_numbers import session_identity
from gnome.claims import count_holding, heldout_claims, paper_claims
from gnome.evaluate import match_truth
from gnome.files import log_to, read_table, write_csv
from gnome.frames import Frames

log = log_to(snakemake.log[0])
settings = snakemake.params.claims
frames = Frames.load(snakemake.input.frames)
truth, truth_file = None, snakemake.input.get("truth")
if truth_file:
    matched, articulators = match_truth(read_table(truth_file), frames.utterance, frames.frame, source=truth_file)
    truth = matched[articulators]
identity = session_identity(
    frames.coords, Model.load(snakemake.input.plain_model), Model.load(snakemake.input.guided_model), truth,
    settings=settings,
)
claims = paper_claims(read_table(snakemake.input.metrics), identity=identity, settings=settings)
claims = heldout_claims(
    claims, read_table(snakemake.input.heldout), read_table(snakemake.input.bootstrap), settings=settings
)
write_csv(claims, snakemake.output.claims)
log.info("%d of %d claims hold in sample", count_holding(claims["holds"]), len(claims))
log.info("held out (%s): %s", claims["heldout_note"].iloc[0],
         ", ".join(f"{count} {value}" for value, count in claims["heldout_holds"].astype(str).value_counts().items()))
