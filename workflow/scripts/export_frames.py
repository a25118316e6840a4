"""The aligned frames as a MATLAB 5.0 MAT-file, for MATLAB and Octave (and R's R.matlab).

In: input.frames (aligned frames file, with its frame rate and alignment method).
Out: output.mat (coords, markers, axes, utterance, frame (0-based), time_s, rate_hz,
alignment_method; see gnome.export.frames_mat), the same bytes on every rerun.
"""

from gnome.export import frames_mat
from gnome.files import atomic_path, log_to
from gnome.frames import Frames

log = log_to(snakemake.log[0])
frames = Frames.load(snakemake.input.frames)
content = frames_mat(frames, source=snakemake.input.frames)
with atomic_path(snakemake.output.mat) as temporary:
    temporary.write_bytes(content)
log.info(
    "wrote %d frames of %d markers (%d bytes)", frames.coords.shape[0], frames.coords.shape[1], len(content)
)
