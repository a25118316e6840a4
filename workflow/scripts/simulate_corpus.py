"""Simulate the speaker: one C3D file per utterance and a CSV of the true articulators.

In: params.simulation (seed, vowels, consonants, reliable VCVs, noise, rate, and the speaker:
"easy" or "calibrated", see docs/simulated-speaker.md).
Out: output.recordings (C3D, in the order of gnome.synth.utterance_ids), output.truth (CSV).
"""

from pathlib import Path

from gnome.files import log_to
from gnome.synth import simulate_corpus, write_corpus

log = log_to(snakemake.log[0])
corpus = simulate_corpus(**snakemake.params.simulation)
written = write_corpus(corpus, Path(snakemake.output.recordings[0]).parent, snakemake.output.truth)
expected = [Path(p) for p in snakemake.output.recordings]
if [Path(p) for p in written] != expected:
    raise RuntimeError(f"the simulator wrote {len(written)} files, the workflow expected {len(expected)}")
log.info(
    "simulated %d utterances, %d frames (speaker %s)",
    len(written),
    len(corpus.truth),
    snakemake.params.simulation["speaker"],
)
