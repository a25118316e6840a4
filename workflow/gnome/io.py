"""Reading and writing marker recordings in any supported format.

The container, :class:`gnome.recording.Recording` (with its :class:`Segment` and
:class:`RecordingError`), lives in :mod:`gnome.recording`, which the format readers
in :mod:`gnome.formats` import; this module dispatches to those readers. Its public
names are :data:`FORMATS`, :func:`detect_format`, :func:`read_recording` and the
C3D and TRC readers and writers :func:`read_c3d`, :func:`write_c3d`,
:func:`write_trc` (``read_c3d`` and ``write_trc`` are those of
:mod:`gnome.formats.c3d` and :mod:`gnome.formats.trc`, named here because the
workflow's scripts read and write C3D and TRC through this module).

Reading. :func:`read_recording` reads any supported file; the format comes from
the file's first bytes or its extension, or is named by ``format=``:

=============  ==================================================  ===================
format         files                                               reader (options)
=============  ==================================================  ===================
``c3d``        C3D (Vicon, Qualisys, ezc3d, ...)                   :func:`read_c3d`
``trc``        TRC text (Vicon, OpenSim, Mokka)                    :func:`gnome.formats.trc.read_trc`
``vicon-csv``  Vicon Nexus CSV export, its Trajectories section    :func:`gnome.formats.vicon_csv.read_vicon_csv`
``pos``        Carstens AG500 / AG501 EMA .pos                     :func:`gnome.formats.carstens.read_pos`
``mview``      MVIEW MATLAB .mat (Haskins and others)              :func:`gnome.formats.mview.read_mview`
``table``      delimited text with a column mapping                :func:`gnome.formats.table.read_table`
=============  ==================================================  ===================

Writing. :func:`write_c3d` and :func:`write_trc` write a Recording (decoded or
animated model output, for example) so that reading the file back gives the same
coordinates to 1e-4 mm and the same gaps. Both write 3-D files: a 2-D recording is
written with z = 0 and reads back with n_dims 3. Segments are not written.

Missing samples in C3D. C3D marks a point as invalid by a negative residual (the
fourth word of the point, ``-1`` by convention). Some writers instead leave the
coordinates at exactly ``(0, 0, 0)`` or, like older ezc3d versions, at ``NaN``.
:func:`read_c3d` treats all three as missing; :func:`write_c3d` writes missing
points as ``(0, 0, 0)`` with residual ``-1``. A consequence: a marker that really
sits at exactly the lab origin is read as missing.

Robustness. Every reader refuses a truncated, corrupt or inconsistent file with a
:class:`RecordingError` that names the file and the problem. C3D and MATLAB files
are parsed by this package's own code (:mod:`gnome.formats.c3d`,
:mod:`gnome.formats.matfile`) rather than by ezc3d or ``scipy.io.loadmat``: both of
those crash the interpreter (segmentation fault) or never return on a few percent
of files with a single corrupted byte.

Limits. A reader builds at most 32 bytes of values per byte of the file it reads
and at most 1 GiB in all (:func:`gnome.formats._common.decoded_limit`); every size
a file declares is checked against that before anything of that size is
allocated, so a decompression bomb or a header that announces billions of frames
is refused in milliseconds. Files over 1 GiB are refused before they are read.
Text cells are decimal numbers only (Python's ``float`` would also take ``1_0``,
``inf`` and non-ASCII digits). A read's memory is the file's bytes, what a
compressed file inflates to, and about twice the returned coordinates; the limits
and the formats are described in ``docs/formats.md``.
"""

from __future__ import annotations

import inspect
import os
from pathlib import Path

import numpy as np

from .files import atomic_path
from .formats.c3d import read_c3d
from .formats.carstens import read_pos
from .formats.mview import read_mview
from .formats.table import read_table
from .formats.trc import read_trc, write_trc
from .formats.vicon_csv import read_vicon_csv
from .recording import Recording, RecordingError, as_3d

__all__ = [
    "FORMATS",
    "detect_format",
    "read_c3d",
    "read_recording",
    "write_c3d",
    "write_trc",
]

#: The formats :func:`read_recording` knows, by the names ``format=`` takes.
FORMATS = ("c3d", "trc", "vicon-csv", "pos", "mview", "table")

#: Formats by file extension, used when the first bytes do not tell.
EXTENSION_FORMATS = {
    ".c3d": "c3d",
    ".trc": "trc",
    ".pos": "pos",
    ".mat": "mview",
    ".csv": "table",
    ".tsv": "table",
    ".tab": "table",
    ".txt": "table",
}

#: Section titles that open a Vicon Nexus CSV export.
VICON_SECTION_TITLES = ("Trajectories", "Devices", "Model Outputs", "Joints", "Segments", "Events")

#: :func:`read_recording` refuses (unless ``check_units=False``) a recording whose
#: markers' median positions all lie within this many millimetres of each other
#: along every axis: no marker or coil set is that small, but metres read as
#: millimetres are (a face 0.1 m across becomes 0.1 mm).
METRES_AS_MM_EXTENT_MM = 0.5


#: How messages name a file of each format.
FORMAT_TITLES = {
    "c3d": "C3D",
    "trc": "TRC",
    "vicon-csv": "Vicon CSV",
    "pos": "Carstens .pos",
    "mview": "MVIEW",
    "table": "table",
}


# ------------------------------------------------------------------ format detection


def _first_bytes(path: Path) -> bytes:
    """The first 512 bytes of ``path``, plus the C3D parameter-section header if the
    first two bytes point at one (so the C3D test can look at its processor byte)."""
    with open(path, "rb") as handle:
        head = handle.read(512)
        if len(head) == 512 and head[1] == 0x50 and head[0] >= 2:
            handle.seek((head[0] - 1) * 512)
            head += handle.read(4)
    return head


def _format_from_text_magic(head: bytes) -> str | None:
    if head.startswith(b"AG50"):
        return "pos"
    if head.startswith(b"MATLAB"):
        return "mview"
    text = head.removeprefix(b"\xef\xbb\xbf")
    if text.startswith(b"PathFileType"):
        return "trc"
    first_line = text.split(b"\n", 1)[0].rstrip(b"\r").decode("latin-1")
    cells = [cell.strip() for cell in first_line.split(",")]
    if cells[0] in VICON_SECTION_TITLES and not any(cells[1:]):
        return "vicon-csv"
    return None


def _looks_like_c3d(head: bytes) -> bool:
    """Header byte 1 is the parameter block (>= 2), byte 2 is 0x50, and the parameter
    section's fourth byte is a processor type (84 Intel, 85 DEC, 86 MIPS)."""
    return len(head) == 516 and head[1] == 0x50 and head[0] >= 2 and head[515] in (84, 85, 86)


def detect_format(path: str | os.PathLike) -> str:
    """The format of a recording file, one of :data:`FORMATS`.

    In this order: first bytes that only one format has: ``AG50`` (Carstens AG501
    .pos), ``MATLAB`` (MVIEW .mat), ``PathFileType`` (TRC), a Vicon Nexus section
    title such as ``Trajectories`` alone on the first line (Vicon CSV); then the
    extension (:data:`EXTENSION_FORMATS`: ``.pos`` without the AG501 header is an
    AG500 file; ``.csv``, ``.tsv``, ``.tab`` and ``.txt`` are delimited tables);
    then a C3D header (second byte 0x50, first byte the parameter block, whose
    fourth byte is a processor type), which is how a C3D file under another name
    (``take.dat``) is found. The C3D test comes after the extension because text
    can pass it by chance (a table whose first line starts ``XPos``).

    Raises
    ------
    RecordingError
        If the file does not exist, is empty, or neither its bytes nor its
        extension tell the format.
    """
    path = Path(path)
    if not path.is_file():
        raise RecordingError(f"recording file {str(path)!r}: no such file")
    try:
        head = _first_bytes(path)
    except OSError as error:
        raise RecordingError(f"recording file {str(path)!r}: cannot be read ({error})") from error
    if not head:
        raise RecordingError(f"recording file {str(path)!r}: is empty")
    found = _format_from_text_magic(head) or EXTENSION_FORMATS.get(path.suffix.lower())
    if found is None and _looks_like_c3d(head):
        found = "c3d"
    if found is None:
        raise RecordingError(
            f"recording file {str(path)!r}: cannot tell the format from the first bytes or the "
            f"extension {path.suffix!r}; pass format= (config corpus.format, gnome --format; "
            f"one of: {', '.join(FORMATS)})"
        )
    return found


# ----------------------------------------------------------------------- reading


#: The reader of each format.
READERS = {
    "c3d": read_c3d,
    "trc": read_trc,
    "vicon-csv": read_vicon_csv,
    "pos": read_pos,
    "mview": read_mview,
    "table": read_table,
}


def _check_recording(recording: Recording, where: str, *, allow_empty_markers: bool, check_units: bool) -> None:
    if recording.n_frames == 0:
        raise RecordingError(f"{where}: has no frames")
    missing = recording.missing  # computed once: the property recomputes it
    empty = missing.all(axis=0)
    if empty.any() and not allow_empty_markers:
        names = [label for label, none in zip(recording.markers, empty) if none]
        raise RecordingError(
            f"{where}: markers with no valid sample: {', '.join(names)} "
            "(drop them, or keep them with allow_empty_markers=True: config corpus.options, "
            "gnome --option allow_empty_markers=true)"
        )
    if check_units:
        seen = ~empty
        if seen.sum() >= 2:
            medians = np.stack(
                [np.median(recording.coords[~missing[:, index], index], axis=0) for index in np.flatnonzero(seen)]
            )  # (n_seen, n_dims)
            extent = float(np.max(medians.max(axis=0) - medians.min(axis=0)))
            if extent < METRES_AS_MM_EXTENT_MM:
                raise RecordingError(
                    f"{where}: the markers' median positions lie within {extent:.3g} mm of each other "
                    "along every axis, which no marker set does: the coordinates look like metres "
                    "while the file says (or the reader assumes) mm; check the units "
                    "(check_units=False skips this test: config corpus.options, gnome --option check_units=false)"
                )


def read_recording(
    path: str | os.PathLike,
    *,
    format: str | None = None,
    allow_empty_markers: bool = False,
    check_units: bool = True,
    **options,
) -> Recording:
    """Read the marker trajectories of a recording file in any supported format.

    Parameters
    ----------
    path : str or path-like
        The file.
    format : str, optional
        One of :data:`FORMATS` (``"c3d"``, ``"trc"``, ``"vicon-csv"``, ``"pos"``,
        ``"mview"``, ``"table"``); by default :func:`detect_format` decides.
    allow_empty_markers : bool, default False
        Keep markers that have no valid sample (all NaN). By default such a marker
        is an error that names it: drop it (for Carstens files by ``channels`` or
        ``drop``), or allow it here.
    check_units : bool, default True
        Refuse a recording whose markers' median positions all lie within
        :data:`METRES_AS_MM_EXTENT_MM` (0.5 mm) of each other along every axis:
        coordinates in metres declared or taken as mm. Needs two markers with data.
    **options
        The options of the format's reader, passed on:

        - ``c3d``: ``include_non_markers`` (:func:`read_c3d`);
        - ``trc``: none (:func:`gnome.formats.trc.read_trc`);
        - ``vicon-csv``: ``strip_subject`` (:func:`gnome.formats.vicon_csv.read_vicon_csv`);
        - ``pos``: ``channels``, ``drop`` (:func:`gnome.formats.carstens.read_pos`);
        - ``mview``: none (:func:`gnome.formats.mview.read_mview`);
        - ``table``: the column mapping ``delimiter``, ``skip_rows``, ``header``,
          ``comment``, ``time_column``, ``time_scale_to_s``, ``rate_hz``,
          ``scale_to_mm``, ``markers``, ``valid_column``, ``missing_values``
          (:func:`gnome.formats.table.read_table`), so a mapping read from YAML
          is passed as ``read_recording(path, format="table", **mapping)``.

    Returns
    -------
    Recording
        ``coords`` (n_frames, n_markers, n_dims) float64 in mm, NaN where missing;
        ``markers``; ``rate_hz``; ``source`` the path; ``segments`` where the file
        has them (MVIEW words and phones), else empty.

    Raises
    ------
    RecordingError
        If the file is missing, empty, truncated, corrupt or inconsistent, has
        repeated marker labels, a marker with no valid sample (see
        ``allow_empty_markers``), implausible units (see ``check_units``), or an
        option names something the file does not have; the message names the file.
    TypeError
        If an option is not one of the format's options.
    """
    path = Path(path)
    if format is None:
        format = detect_format(path)
    elif format not in FORMATS:
        raise RecordingError(
            f"recording file {str(path)!r}: format {format!r} is not known (known: {', '.join(FORMATS)})"
        )
    reader = READERS[format]
    accepted = [
        name
        for name, parameter in inspect.signature(reader).parameters.items()
        if parameter.kind is inspect.Parameter.KEYWORD_ONLY
    ]
    unknown = sorted(set(options) - set(accepted))
    if unknown:
        raise TypeError(
            f"read_recording {str(path)!r}: format {format!r} has no option {', '.join(map(repr, unknown))} "
            f"(its options: {', '.join(accepted) or 'none'}; every format takes allow_empty_markers, check_units)"
        )
    recording = reader(path, **options)
    where = f"{FORMAT_TITLES[format]} file {str(path)!r}"
    _check_recording(recording, where, allow_empty_markers=allow_empty_markers, check_units=check_units)
    return recording


# ----------------------------------------------------------------------- writing


def write_c3d(path: str | os.PathLike, recording: Recording) -> None:
    """Write a Recording as a C3D file (float format, POINT data only, units mm).

    Missing samples are written as (0, 0, 0) with residual -1, present ones with
    residual 0, so :func:`read_c3d` reads the same NaN pattern back. Coordinates are
    stored as float32 (about 1e-4 mm resolution for coordinates below 2 m); a present
    point that is (0, 0, 0) in float32 reads back as missing (see the module notes).
    A 2-D recording is written with z = 0 (C3D points are 3-D) and reads back as
    3-D. Segments are not written.

    The file is written to a temporary name in the same directory and renamed into
    place, so a crash never leaves a partial file under ``path``. The bytes depend
    only on the recording: ezc3d writes no date, time or user name (checked for
    ezc3d 1.5-1.7; it does write its own version in the EZC3D group, so files from
    different ezc3d versions may differ).

    Parameters
    ----------
    path : str or path-like
        The C3D file to create or replace; its directory must exist.
    recording : Recording
        At least one frame and one marker; labels are written as given.

    Raises
    ------
    RecordingError
        If the recording is empty or a label is longer than C3D allows.
    FileNotFoundError
        If the directory of ``path`` does not exist.
    """
    import ezc3d

    path = Path(path)
    if not isinstance(recording, Recording):
        raise TypeError(f"write_c3d {str(path)!r}: recording must be a Recording, got {type(recording).__name__}")
    if recording.n_frames == 0 or recording.n_markers == 0:
        raise RecordingError(
            f"C3D file {str(path)!r}: cannot write a recording with {recording.n_frames} frames "
            f"and {recording.n_markers} markers"
        )
    if recording.n_markers > 255:
        raise RecordingError(f"C3D file {str(path)!r}: {recording.n_markers} markers, at most 255 can be written")
    too_long = [label for label in recording.markers if len(label.encode("ascii", "replace")) > 255]
    if too_long:
        raise RecordingError(f"C3D file {str(path)!r}: labels longer than 255 characters: {too_long}")
    directory = path.parent
    if not directory.is_dir():
        raise FileNotFoundError(f"C3D file {str(path)!r}: directory {str(directory)!r} does not exist")

    missing = recording.missing  # (n_frames, n_markers)
    coords = np.where(missing[:, :, None], 0.0, as_3d(recording))
    points = np.ones((4, recording.n_markers, recording.n_frames), dtype=np.float64)
    points[:3] = np.transpose(coords, (2, 1, 0))
    residuals = np.where(missing.T, -1.0, 0.0)[None, :, :]

    c3d = ezc3d.c3d()
    c3d["parameters"]["POINT"]["RATE"]["value"] = [float(recording.rate_hz)]
    c3d["parameters"]["POINT"]["LABELS"]["value"] = list(recording.markers)
    c3d["parameters"]["POINT"]["DESCRIPTIONS"]["value"] = [""] * recording.n_markers
    c3d["parameters"]["POINT"]["UNITS"]["value"] = ["mm"]
    c3d["data"]["points"] = points
    c3d["data"]["meta_points"] = {
        "residuals": residuals,
        "camera_masks": np.zeros((7, recording.n_markers, recording.n_frames), dtype=bool),
    }

    # The temporary name keeps ".c3d": ezc3d appends that extension otherwise.
    with atomic_path(path) as temporary:
        c3d.write(str(temporary))
