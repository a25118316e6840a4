"""Which way a recording's axes point, and turning recordings into the anatomical frame.

Every stage after reading (cleaning, alignment, models, figures, the explorer, animations)
works in one *anatomical frame*, whatever system recorded the data:

- 3-D data: column 0 **lateral** (+ towards the speaker's left), column 1 **anterior**
  (+ forward, out of the mouth), column 2 **vertical** (+ up);
- 2-D (midsagittal) data: column 0 **anterior**, column 1 **vertical**.

Guide ``axes`` letters name these directions: ``x`` lateral, ``y`` anterior, ``z``
vertical, so 2-D data take ``y`` and ``z`` only (:func:`gnome.model.guide_columns`).

An *axes mapping* says, for each anatomical direction, which axis of the recording, with
which sign, points that way; the recording's axes are named ``x``, ``y``, ``z`` in the
order the file stores them (``x``, ``y`` for 2-D data)::

    {"lateral": "+y", "anterior": "+x", "vertical": "+z"}    # Carstens AG500/AG501, MVIEW
    {"lateral": "+x", "anterior": "+y", "vertical": "+z"}    # the study's C3D files
    {"anterior": "+x", "vertical": "+y"}                     # 2-D midsagittal tables

``{"anterior": "-x"}`` says that the recording's x grows towards the back of the head, so
the anatomical anterior coordinate is minus the recording's x. :func:`default_axes` gives
each format's assumed convention (:data:`FORMAT_AXES`), :func:`orient` applies a mapping to
a :class:`gnome.recording.Recording`, :func:`to_anatomical` and :func:`from_anatomical` to arrays.

The anatomical frame is left-handed (lateral x anterior = down), so a right-handed lab frame
maps onto it by a mirror image as well as a permutation. Nothing in the workflow rotates one
frame into the other, so that is harmless: the mapping only renames and flips axes.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace

import numpy as np

from .io import FORMAT_TITLES, FORMATS, detect_format
from .recording import Recording

__all__ = [
    "ANATOMICAL_AXES",
    "FORMAT_AXES",
    "PLANAR_AXES",
    "STUDY_AXES",
    "SessionAxes",
    "axes_from_array",
    "axes_to_array",
    "check_axes",
    "default_axes",
    "describe_axes",
    "from_anatomical",
    "orient",
    "resolve_axes",
    "session_axes",
    "to_anatomical",
]

#: The anatomical directions, in the column order of oriented data, by number of dimensions.
ANATOMICAL_AXES = {3: ("lateral", "anterior", "vertical"), 2: ("anterior", "vertical")}

#: The names of a recording's own axes, in the order the file stores them.
RECORDING_AXES = {3: "xyz", 2: "xy"}

#: The study's convention (C3D, TRC and Vicon CSV files): x lateral, y anterior, z vertical.
STUDY_AXES = {"lateral": "+x", "anterior": "+y", "vertical": "+z"}

#: Carstens AG500/AG501 and MVIEW: x anterior, z vertical, and y the speaker's left, which
#: makes the system's frame right-handed (forward x up = left).
EMA_AXES = {"lateral": "+y", "anterior": "+x", "vertical": "+z"}

#: 2-D (midsagittal) data of any format: x anterior, y vertical.
PLANAR_AXES = {"anterior": "+x", "vertical": "+y"}

#: The default 3-D mapping of each format of :data:`gnome.io.FORMATS`.
FORMAT_AXES = {
    "c3d": STUDY_AXES,
    "trc": STUDY_AXES,
    "vicon-csv": STUDY_AXES,
    "table": STUDY_AXES,
    "pos": EMA_AXES,
    "mview": EMA_AXES,
}

DEFAULT_KEY = "corpus.axes"


def _signed_axes(n_dims: int) -> list[str]:
    return [f"{sign}{axis}" for axis in RECORDING_AXES[n_dims] for sign in "+-"]


def _words(names: Sequence[str]) -> str:
    return " and ".join(names) if len(names) < 3 else f"{', '.join(names[:-1])} and {names[-1]}"


def _check_n_dims(n_dims) -> int:
    if isinstance(n_dims, bool) or n_dims not in (2, 3):
        raise ValueError(f"n_dims must be 2 (midsagittal data) or 3, got {n_dims!r}")
    return int(n_dims)


def default_axes(format: str, n_dims: int) -> dict[str, str]:
    """The axes mapping a format's files are assumed to have.

    Parameters
    ----------
    format : str
        One of :data:`gnome.io.FORMATS`.
    n_dims : int
        3, or 2 for midsagittal data.

    Returns
    -------
    dict
        3-D: :data:`FORMAT_AXES` of the format (C3D, TRC, Vicon CSV and tables the study's
        lateral +x, anterior +y, vertical +z; Carstens ``.pos`` and MVIEW lateral +y,
        anterior +x, vertical +z); 2-D, any format: anterior +x, vertical +y.

    Raises
    ------
    ValueError
        If the format is not known or ``n_dims`` is not 2 or 3.
    """
    if format not in FORMAT_AXES:
        raise ValueError(f"format {format!r} is not known (known: {', '.join(FORMATS)})")
    n_dims = _check_n_dims(n_dims)
    return dict(PLANAR_AXES if n_dims == 2 else FORMAT_AXES[format])


def check_axes(axes, n_dims: int | None = None, *, key: str = DEFAULT_KEY, context: str | None = None) -> dict[str, str]:
    """An axes mapping, checked for data of ``n_dims`` dimensions, in anatomical order.

    Each direction of :data:`ANATOMICAL_AXES` (lateral, anterior, vertical for 3-D data;
    anterior and vertical for 2-D data) must be given once, as a sign and a recording axis
    (``"+x"``, ``"-y"``, ...: x, y or z for 3-D data, x or y for 2-D data), and each recording
    axis may point one way only. Case and surrounding spaces are ignored.

    Parameters
    ----------
    axes : mapping of str to str
    n_dims : int, optional
        3, or 2 for midsagittal data. None (a config checked before any data are read) takes
        the mapping's own: 3-D when it names ``lateral`` or a recording axis z, else 2-D.
    key : str
        How messages name the mapping (the config key).
    context : str, optional
        Appended to messages about the dimensions, e.g. which recording is 2-D.

    Returns
    -------
    dict
        The mapping with its keys in anatomical order and its values as ``"+x"``, ...

    Raises
    ------
    ValueError
        Naming ``key`` (and the direction, ``key.direction``): the mapping is not a mapping,
        names a direction that is not known or that the data have not (2-D data have no
        lateral axis), lacks a direction, gives a value that is not a sign and a recording
        axis, or gives one recording axis twice.
    """
    if not isinstance(axes, Mapping):
        raise ValueError(
            f"{key}: must be a mapping of lateral (3-D data only), anterior and vertical to a sign "
            f"and a recording axis such as '+x', got {axes!r}"
        )
    if n_dims is None:
        uses_z = any(isinstance(value, str) and value.strip().lower().endswith("z") for value in axes.values())
        n_dims = 3 if "lateral" in axes or uses_z else 2
    n_dims = _check_n_dims(n_dims)
    where = f" ({context})" if context else ""
    directions = ANATOMICAL_AXES[n_dims]
    known = ANATOMICAL_AXES[3]
    unknown = [str(name) for name in axes if name not in known]
    if unknown:
        verb = "is not a direction" if len(unknown) == 1 else "are not directions"
        raise ValueError(f"{key}: {', '.join(map(repr, unknown))} {verb} (directions are: {', '.join(known)})")
    if n_dims == 2 and "lateral" in axes:
        raise ValueError(
            f"{key}.lateral: 2-D (midsagittal) data have no lateral axis{where}; "
            "give anterior and vertical only, as recording axes x and y"
        )
    choices = _signed_axes(n_dims)
    checked, taken = {}, {}
    for direction in directions:
        if direction not in axes:
            raise ValueError(f"{key}.{direction}: missing{where}; {n_dims}-D data need {_words(directions)}")
        value = axes[direction]
        text = value.strip().lower() if isinstance(value, str) else None
        if text not in choices:
            if n_dims == 2 and text in ("+z", "-z"):
                raise ValueError(
                    f"{key}.{direction}: {value!r}: 2-D data have the recording axes x and y only{where}"
                )
            raise ValueError(
                f"{key}.{direction}: {value!r} is not a sign and a recording axis "
                f"(one of {', '.join(choices)})"
            )
        axis = text[1]
        if axis in taken:
            raise ValueError(
                f"{key}: recording axis {axis} is given twice ({taken[axis]} {axes[taken[axis]]!r}, "
                f"{direction} {value!r}); each recording axis points one way"
            )
        taken[axis] = direction
        checked[direction] = text
    return checked


def resolve_axes(axes, *, format: str, n_dims: int, key: str = DEFAULT_KEY, context: str | None = None):
    """The checked mapping ``axes``, or the format's default (:func:`default_axes`) when it is None."""
    if axes is None:
        return default_axes(format, n_dims)
    return check_axes(axes, n_dims, key=key, context=context)


def _plan(axes, n_dims: int) -> tuple[np.ndarray, np.ndarray]:
    """For each anatomical column, the recording column it comes from and the sign (+1 or -1)."""
    checked = check_axes(axes, n_dims)
    letters = RECORDING_AXES[n_dims]
    columns = np.array([letters.index(value[1]) for value in checked.values()], dtype=np.intp)
    signs = np.array([1.0 if value[0] == "+" else -1.0 for value in checked.values()])
    return columns, signs


def _as_coords(coords, function: str) -> np.ndarray:
    coords = np.asarray(coords, dtype=np.float64)
    if coords.ndim < 1 or coords.shape[-1] not in (2, 3):
        raise ValueError(f"{function}: coords must have a last axis of length 2 or 3, got shape {coords.shape}")
    return coords


def to_anatomical(coords, axes) -> np.ndarray:
    """Coordinates of shape (..., n_dims) on the recording's axes, in the anatomical frame.

    Column ``i`` of the result is the recording column that ``axes`` names for anatomical
    direction ``i``, times its sign. NaN (missing samples) stays NaN.

    Raises
    ------
    ValueError
        If ``coords`` do not end in 2 or 3 coordinates, or ``axes`` is not a valid mapping for
        them (:func:`check_axes`).
    """
    coords = _as_coords(coords, "to_anatomical")
    columns, signs = _plan(axes, coords.shape[-1])
    return coords[..., columns] * signs


def from_anatomical(coords, axes) -> np.ndarray:
    """The inverse of :func:`to_anatomical`: anatomical coordinates back on the recording's axes.

    For writing model output (decoded or animated markers) in the lab's own frame.
    """
    coords = _as_coords(coords, "from_anatomical")
    columns, signs = _plan(axes, coords.shape[-1])
    restored = np.empty_like(coords)
    restored[..., columns] = coords * signs
    return restored


def orient(recording: Recording, axes) -> Recording:
    """The recording with its coordinates in the anatomical frame.

    Parameters
    ----------
    recording : Recording
        Coordinates on the recording system's axes, shape (n_frames, n_markers, n_dims).
    axes : mapping of str to str
        Which recording axis, with its sign, points to the speaker's left (``lateral``, 3-D
        only), forward (``anterior``) and up (``vertical``); see :func:`check_axes`.

    Returns
    -------
    Recording
        The same markers, rate, source and segments; ``coords`` of shape (n_frames,
        n_markers, n_dims) with columns lateral, anterior, vertical (3-D) or anterior,
        vertical (2-D).

    Raises
    ------
    ValueError
        If ``axes`` is not a valid mapping for the recording's dimensions; the message names
        the config key and the recording.
    """
    if not isinstance(recording, Recording):
        raise TypeError(f"orient: recording must be a gnome.recording.Recording, got {type(recording).__name__}")
    context = f"recording {recording.source!r} is {recording.n_dims}-D" if recording.source else None
    check_axes(axes, recording.n_dims, context=context)
    return replace(recording, coords=to_anatomical(recording.coords, axes))


def describe_axes(axes) -> str:
    """A mapping in words, such as ``"lateral = +y, anterior = +x, vertical = +z"``."""
    return ", ".join(f"{direction} = {value}" for direction, value in axes.items())


def axes_to_array(axes) -> np.ndarray:
    """A mapping as the string array a frames file stores (key ``recording_axes``).

    One entry per anatomical direction, in anatomical order: ``["+y", "+x", "+z"]`` says that
    lateral is the recording's +y, anterior its +x and vertical its +z; two entries (anterior,
    vertical) for 2-D data.
    """
    return np.asarray(list(axes.values()), dtype=str)


def axes_from_array(array) -> dict[str, str]:
    """The mapping of a frames file's ``recording_axes`` array (:func:`axes_to_array`)."""
    values = [str(value) for value in np.asarray(array).ravel()]
    if len(values) not in ANATOMICAL_AXES:
        raise ValueError(f"recording_axes: expected 2 or 3 entries, got {values}")
    return check_axes(dict(zip(ANATOMICAL_AXES[len(values)], values)), len(values), key="recording_axes")


@dataclass(frozen=True)
class SessionAxes:
    """The axes mapping a session was read with, and where it came from.

    Attributes
    ----------
    axes : dict
        The mapping (:func:`check_axes`), in anatomical order.
    formats : tuple of str
        The formats of the session's files, in first-seen order.
    from_config : bool
        True when the mapping was given (``corpus.axes``), False for the formats' default.
    """

    axes: dict
    formats: tuple
    from_config: bool

    def describe(self) -> str:
        """The mapping and its origin, for a log: ``"lateral = +y, ... (default of Carstens .pos files)"``."""
        titles = " and ".join(FORMAT_TITLES.get(name, name) for name in self.formats)
        origin = DEFAULT_KEY if self.from_config else f"default of {titles} files"
        return f"{describe_axes(self.axes)} ({origin})"


def session_axes(
    paths: Sequence[str | os.PathLike], *, format: str | None = None, axes=None, n_dims: int, key: str = DEFAULT_KEY
) -> SessionAxes:
    """The one axes mapping the recordings of a session are read with.

    ``axes`` (the config's ``corpus.axes``) when given, else the default of the files' format
    (``format``, or each file's :func:`gnome.io.detect_format`).

    Raises
    ------
    ValueError
        If ``axes`` is not valid for ``n_dims``-D data, or ``axes`` is None and the files are of
        formats whose defaults differ (then ``corpus.axes`` must say which applies).
    """
    formats = list(dict.fromkeys(format or detect_format(path) for path in paths))
    if not formats:
        raise ValueError("session_axes: no recording files")
    if axes is not None:
        return SessionAxes(check_axes(axes, n_dims, key=key), tuple(formats), True)
    defaults = {name: default_axes(name, n_dims) for name in formats}
    first = defaults[formats[0]]
    for name in formats[1:]:
        if defaults[name] != first:
            raise ValueError(
                f"{key}: the recordings are {FORMAT_TITLES[formats[0]]} files ({describe_axes(first)}) "
                f"and {FORMAT_TITLES[name]} files ({describe_axes(defaults[name])}), whose default axes "
                f"differ; set {key} to the axes all of them share"
            )
    return SessionAxes(first, tuple(formats), False)
