"""The aligned frames and the models' scores in files MATLAB, Octave and R read without gnoME.

:func:`frames_mat` turns an aligned frames file (:class:`gnome.frames.Frames`) into the bytes
of a MATLAB 5.0 MAT-file; :func:`score_table` gives the scores of its frames by a model as a
table (utterance, frame, time_s, one column per component). Both are pure: the caller writes
the result (atomically, with :mod:`gnome.files`).
"""

from __future__ import annotations

import io

import numpy as np
import pandas as pd

# scipy.io.savemat writes through this writer but fixes two things the file cannot have here:
# a header stamped with the time of writing (the file must be the same bytes on every rerun)
# and ASCII-only text (a marker or utterance name may be any Unicode string).
from scipy.io.matlab._mio5 import MatFile5Writer

#: The header text of the MAT-file (at most 116 bytes), the same on every run.
MAT_HEADER_TEXT = "MATLAB 5.0 MAT-file, Platform: gnome, aligned frames (frame is 0-based), no time stamp"

#: The names of the coordinate columns, by number of dimensions (see gnome.axes).
AXIS_NAMES = {3: ("lateral", "anterior", "vertical"), 2: ("anterior", "vertical")}

#: The table columns before the component scores.
SCORE_KEYS = ("utterance", "frame", "time_s")


def _mat_header(text=MAT_HEADER_TEXT):
    """The 128-byte header of a MAT-file of version 5: text padded with spaces, version 0x0100, 'IM'."""
    encoded = text.encode("ascii")
    if len(encoded) > 116:
        raise ValueError(f"MAT-file header text is {len(encoded)} bytes, at most 116 fit")
    # The version and endian indicator as savemat writes them, in the machine's byte order.
    return encoded.ljust(116, b" ") + b"\0" * 8 + np.uint16(0x0100).tobytes() + np.uint16(0x4D49).tobytes()


def _cell(names):
    """A column cell array of char (MATLAB ``{'a'; 'b'}``) from a sequence of strings."""
    cell = np.empty((len(names), 1), dtype=object)
    for row, name in enumerate(names):
        cell[row, 0] = str(name)
    return cell


def _rate_hz(frames, source):
    if frames.rate_hz is None:
        raise ValueError(f"{source}: has no rate_hz (the frame rate); it comes from cleaning's frames file")
    return frames.rate_hz


def frame_times(frames, *, source="frames"):
    """Time of each frame from its utterance's start: ``frame / rate_hz`` seconds, shape (n_frames,)."""
    return frames.frame.astype(np.float64) / _rate_hz(frames, source)


def frames_mat(frames, *, source="frames"):
    """The bytes of a MAT-file (MATLAB 5.0, uncompressed) holding an aligned frames file.

    Variables (1-D ones as columns, n x 1):

    - ``coords`` : double, (n_frames, n_markers, n_dims), mm, in the anatomical frame
    - ``markers`` : cell of char, (n_markers, 1), in the order of ``coords``' second axis
    - ``axes`` : cell of char, (n_dims, 1): ``lateral``, ``anterior``, ``vertical`` (2-D: the last two)
    - ``utterance`` : cell of char, (n_frames, 1), the utterance of each frame
    - ``frame`` : double, (n_frames, 1), 0-based frame index within the utterance
    - ``time_s`` : double, (n_frames, 1), ``frame / rate_hz``, seconds from the utterance's start
    - ``rate_hz`` : double scalar, frames per second
    - ``alignment_method`` : char, how head motion was removed (``none`` when it was not)

    Names are written as UTF-8 text (MATLAB and scipy read any name back as written; Octave
    reads ASCII names right). The same frames give the same bytes: the header has no time
    stamp.

    Parameters
    ----------
    frames : gnome.frames.Frames
        An aligned frames file (with ``rate_hz`` and ``alignment_method``).
    source : str
        How error messages name the frames (the file's path).

    Raises
    ------
    ValueError
        A frames file without ``rate_hz`` or ``alignment_method``.
    """
    if frames.alignment_method is None:
        raise ValueError(f"{source}: has no alignment_method; frames.mat is made from the aligned frames file")
    coords = frames.coords
    n_dims = coords.shape[2]
    frame = frames.frame
    variables = {
        "coords": coords,
        "markers": _cell(frames.markers.tolist()),
        "axes": _cell(AXIS_NAMES[n_dims]),
        "utterance": _cell(frames.utterance.tolist()),
        # double, not int64: MATLAB's integer arithmetic would round frame / rate_hz.
        "frame": frame.astype(np.float64).reshape(-1, 1),
        "time_s": frame_times(frames, source=source).reshape(-1, 1),
        "rate_hz": np.float64(_rate_hz(frames, source)),
        "alignment_method": frames.alignment_method,
    }
    stream = io.BytesIO()
    stream.write(_mat_header())
    writer = MatFile5Writer(stream, unicode_strings=True, oned_as="column")
    writer.put_variables(variables, write_header=False)
    return stream.getvalue()


def score_table(model, frames, *, source="model", frames_source="frames"):
    """The scores of the frames by ``model``: one row per frame, one column per component.

    Columns ``utterance`` (str), ``frame`` (0-based within the utterance), ``time_s``
    (``frame / rate_hz``), then one column per component named after it (``jaw open/close``,
    or ``c1``... for a plain model), holding ``model.transform`` of the frames.

    Parameters
    ----------
    model : gnome.Model
        Fitted; when loaded from a model file its ``markers_`` must be the frames' markers.
    frames : gnome.frames.Frames
        With ``rate_hz``.
    source, frames_source : str
        How error messages name the model and the frames (their files' paths).

    Raises
    ------
    ValueError
        The model's markers are not the frames' (another run's model), a component name is
        repeated or is one of ``utterance``, ``frame``, ``time_s``, or the frames have no rate.
    """
    coords = frames.coords
    markers = frames.markers.tolist()
    model_markers = getattr(model, "markers_", None)
    if model_markers is not None and [str(m) for m in model_markers] != markers:
        raise ValueError(
            f"{source}: the model's markers ({', '.join(map(str, model_markers))}) are not those of the "
            f"frames ({', '.join(markers)}); the model was fitted on other frames"
        )
    names = [str(name) for name in model.component_names_]
    for name in names:
        if name in SCORE_KEYS:
            raise ValueError(
                f"{source}: component {name!r} has the name of a column of the score table "
                f"({', '.join(SCORE_KEYS)}); rename it in the guide set"
            )
        if names.count(name) > 1:
            raise ValueError(f"{source}: component name {name!r} is given to {names.count(name)} components")
    times = frame_times(frames, source=frames_source)
    scores = model.transform(coords.reshape(len(coords), -1))
    table = pd.DataFrame(scores, columns=names)
    table.insert(0, "time_s", times)
    table.insert(0, "frame", frames.frame)
    table.insert(0, "utterance", pd.array(frames.utterance.tolist(), dtype=object))
    return table
