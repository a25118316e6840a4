"""Remove head motion: fit the head reference markers of every frame onto a reference.

In: input.frames (cleaned frames file), params.alignment (the alignment section of
config: method, reference markers, weights, reference configuration, thresholds).
Out: output.frames (aligned frames file: coords, markers, utterance, frame, and the
head reference it was aligned onto), output.residual (per frame: RMS distance of the
reference markers after the fit, mm), output.reference (the reference configuration),
output.flagged (per frame: residual, worst marker, deformation, flagged and why).
"""

import warnings

import pandas as pd

from gnome.alignment import align_frames
from gnome.files import log_to, write_csv
from gnome.frames import Frames

log = log_to(snakemake.log[0])
warnings.showwarning = lambda message, *args, **kwargs: log.warning("%s", message)
frames = Frames.load(snakemake.input.frames)
settings = snakemake.params.alignment
result = align_frames(
    frames.coords,
    frames.markers.tolist(),
    frames.utterance,
    frames.frame,
    method=settings["method"],
    reference_markers=settings["reference_markers"],
    weights=settings["weights"],
    reference=settings["reference"],
    reference_utterance=settings["reference_utterance"],
    reference_frame=settings["reference_frame"],
    residual_threshold_mm=settings["residual_threshold_mm"],
    warn_ratio=settings["warn_ratio"],
)
frames.aligned(
    result["aligned"],
    method=settings["method"],
    reference_markers=settings["reference_markers"],
    reference_shape=result["target"],
    weights=settings["weights"],
    residual_mm=result["residual"],
).save(snakemake.output.frames)
write_csv(
    pd.DataFrame({"utterance": frames.utterance, "frame": frames.frame, "rms_mm": result["residual"]}),
    snakemake.output.residual,
)
axes = ["x", "y", "z"][: result["target"].shape[1]]
reference = pd.DataFrame(result["target"], columns=axes)
reference.insert(0, "marker", settings["reference_markers"])
write_csv(reference, snakemake.output.reference)
write_csv(result["flagged"], snakemake.output.flagged)
log.info(
    "aligned %d frames by %s; %d flagged",
    result["aligned"].shape[0],
    settings["method"],
    int(result["flagged"]["flagged"].sum()),
)
