"""Remove spikes, fill short gaps and keep the markers and utterances that are complete.

In: input.recordings (recording files of one session), input.intervals (the CSV of intervals
that cuts them into utterances, when config names one) or input.textgrids (the recordings'
Praat TextGrids, which read_session finds by the pattern in params.reading), params.reading (format, reader
options, how to cut recordings into utterances), params.axes (config corpus.axes: which
recording axis points to the speaker's left, forward and up; null for the format's default),
params.cleaning (keyword arguments of gnome.clean.clean_session).
Out: output.frames (frames file of the kept markers and utterances, in the anatomical frame,
with the recording axes it was read with as recording_axes),
output.availability (utterance x marker share of frames present after filling),
output.filled and output.spikes (samples filled, and removed as spikes, per utterance
and marker), output.lowpass (per marker: the low-pass cutoff and order, the runs of samples
filtered and those too short to filter), output.selection (every marker and utterance: kept
or dropped, and why).
"""

from gnome.axes import axes_to_array, session_axes
from gnome.clean import clean_session
from gnome.files import log_to, write_csv
from gnome.frames import Frames
from gnome.lowpass import describe_lowpass
from gnome.reading import read_configured_session

log = log_to(snakemake.log[0])
reading = snakemake.params.reading
recordings = read_configured_session(
    snakemake.input.recordings,
    reading,
    intervals=snakemake.input.get("intervals"),
    axes=snakemake.params.axes,
)
axes = session_axes(
    snakemake.input.recordings,
    format=reading["format"],
    axes=snakemake.params.axes,
    n_dims=next(iter(recordings.values())).n_dims,
)
log.info("recording axes: %s", axes.describe())
session = clean_session(recordings, **snakemake.params.cleaning)
selection = session.selection
Frames(
    coords=session.coords,
    markers=session.markers,
    utterance=session.utterance,
    frame=session.frame,
    rate_hz=session.rate_hz,
    recording_axes=axes_to_array(axes.axes),
).save(snakemake.output.frames)
write_csv(session.availability, snakemake.output.availability, index=True)
write_csv(session.filled, snakemake.output.filled, index=True)
write_csv(session.spikes, snakemake.output.spikes, index=True)
write_csv(session.lowpass, snakemake.output.lowpass, index=True)
log.info("%s", describe_lowpass(session.lowpass))
write_csv(selection.table(session.availability.columns, session.availability.index), snakemake.output.selection)
log.info(
    "kept %d markers x %d utterances (%d frames); selection %s%s",
    len(selection.markers),
    len(selection.utterances),
    session.coords.shape[0],
    selection.method,
    " (proven optimal)" if selection.optimal else "",
)
