"""The frames file: the pooled frames of a session, cleaned or with head motion removed.

Cleaning (``results/clean/frames.npz``) writes the frames of every kept utterance with
the session's frame rate and the recording axes; head alignment
(``results/aligned/frames.npz``) writes the same frames in the head's frame with what
the alignment used. Every later stage reads the aligned file. :class:`Frames` is that
contract: what is always there, and the parts only one of the two files has, which
are ``None`` when a file lacks them.

The file is an uncompressed NPZ (``numpy.savez``) of plain arrays, strings as
fixed-width unicode so it loads without pickle; the same frames give the same bytes
(zip entries carry a fixed time stamp and are written in a fixed order).

==========================  =====================================  ===========================
array                       shape, type                            written by
==========================  =====================================  ===========================
``coords``                  (n_frames, n_markers, n_dims) float64  both; mm, NaN where missing
``markers``                 (n_markers,) str                       both
``utterance``               (n_frames,) str                        both
``frame``                   (n_frames,) int64                      both; index within the utterance
``reference_residual_mm``   (n_frames,) float64                    alignment
``reference_markers``       (n_reference,) str                     alignment
``reference_shape``         (n_reference, n_dims) float64          alignment
``alignment_method``        () str                                 alignment
``reference_weights``       (n_reference,) float64                 alignment; NaN: no weight
``rate_hz``                 () float64                             both (older files may lack it)
``recording_axes``          (n_dims,) str                          cleaning (:func:`gnome.axes.axes_to_array`)
==========================  =====================================  ===========================
"""

from __future__ import annotations

import os
import zipfile
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np

from .files import atomic_path

__all__ = ["Frames", "FramesError"]

#: The arrays every frames file has.
REQUIRED = ("coords", "markers", "utterance", "frame")

#: The arrays head alignment adds; a file has all of them or none.
ALIGNMENT = ("reference_residual_mm", "reference_markers", "reference_shape", "alignment_method", "reference_weights")


class FramesError(ValueError):
    """A frames file, or frames, that do not hold to the contract; the message names the file."""


def _strings(values, name: str, where: str) -> np.ndarray:
    array = np.asarray(values)
    if array.dtype.kind not in "US" and array.size:
        # Names are strings: a number here means the file was not written as a frames file.
        if not all(isinstance(value, str) for value in array.ravel().tolist()):
            raise FramesError(f"{where}: {name} must be strings, got {array.dtype}")
    return np.asarray(array, dtype=str)


@dataclass(frozen=True, eq=False)
class Frames:
    """The pooled frames of a session, as the frames file stores them.

    Attributes
    ----------
    coords : ndarray, shape (n_frames, n_markers, n_dims), float64
        Marker positions in mm, NaN where missing; ``n_dims`` 3, or 2 for midsagittal data.
    markers : ndarray of str, shape (n_markers,)
        Marker names, in the order of ``coords`` axis 1.
    utterance : ndarray of str, shape (n_frames,)
        The utterance of each frame.
    frame : ndarray of int64, shape (n_frames,)
        Each frame's 0-based index within its utterance.
    rate_hz : float or None
        Frames per second; None for a file written before the rate was stored.
    recording_axes : ndarray of str, shape (n_dims,), or None
        How the recording's axes map to anatomical ones (the cleaned file only).
    alignment_method : str or None
        How head motion was removed (``kabsch``, ``weighted``, ``umeyama``, ``affine``,
        ``none``); None for frames that were not aligned. The four ``reference_*``
        attributes are None exactly when this is.
    reference_markers : ndarray of str, shape (n_reference,), or None
        The head reference markers the frames were aligned on.
    reference_shape : ndarray, shape (n_reference, n_dims), or None
        The reference configuration they were fitted onto, mm.
    reference_weights : ndarray, shape (n_reference,), or None
        The weight of each reference marker, NaN where none was given (float64, or
        int64 when every marker has a whole-number weight).
    reference_residual_mm : ndarray, shape (n_frames,), or None
        Per frame, the RMS distance of the reference markers after the fit.

    Raises
    ------
    FramesError
        If a shape disagrees with the others, a name array is not strings, only some of
        the alignment parts are given, or the rate is not a positive finite number.
    """

    coords: np.ndarray
    markers: np.ndarray
    utterance: np.ndarray
    frame: np.ndarray
    rate_hz: float | None = None
    recording_axes: np.ndarray | None = None
    alignment_method: str | None = None
    reference_markers: np.ndarray | None = None
    reference_shape: np.ndarray | None = None
    reference_weights: np.ndarray | None = None
    reference_residual_mm: np.ndarray | None = None
    source: str | None = None

    def __post_init__(self) -> None:
        where = f"frames file {self.source!r}" if self.source is not None else "frames"
        coords = np.asarray(self.coords, dtype=np.float64)
        markers = _strings(self.markers, "markers", where)
        if coords.ndim != 3 or coords.shape[1] != markers.size or markers.ndim != 1:
            raise FramesError(f"{where}: coords of shape {coords.shape} do not match {markers.size} markers")
        n_frames, _, n_dims = coords.shape
        utterance = _strings(self.utterance, "utterance", where)
        frame = np.asarray(self.frame)
        if frame.size and frame.dtype.kind not in "iu":
            raise FramesError(f"{where}: frame must be whole numbers, got {frame.dtype}")
        frame = frame.astype(np.int64)
        for name, array in (("utterance", utterance), ("frame", frame)):
            if array.shape != (n_frames,):
                raise FramesError(f"{where}: {name} must have shape ({n_frames},), got {array.shape}")
        values = {"coords": coords, "markers": markers, "utterance": utterance, "frame": frame}

        if self.rate_hz is not None:
            rate = float(np.asarray(self.rate_hz, dtype=np.float64))
            if not (np.isfinite(rate) and rate > 0):
                raise FramesError(f"{where}: rate_hz must be a positive number of frames per second, got {rate!r}")
            values["rate_hz"] = rate
        if self.recording_axes is not None:
            values["recording_axes"] = _strings(self.recording_axes, "recording_axes", where).ravel()

        given = [name for name in ALIGNMENT if getattr(self, name) is not None]
        if given and len(given) != len(ALIGNMENT):
            absent = [name for name in ALIGNMENT if name not in given]
            raise FramesError(
                f"{where}: has {', '.join(given)} but not {', '.join(absent)}; the alignment parts come together"
            )
        if given:
            reference = _strings(self.reference_markers, "reference_markers", where).ravel()
            # Weights and shape keep their number type (a config's whole-number weights
            # stay whole numbers in the model file), so only their kind is checked.
            shape = np.asarray(self.reference_shape)
            weights = np.asarray(self.reference_weights).ravel()
            residual = np.asarray(self.reference_residual_mm, dtype=np.float64)
            for name, array in (("reference_shape", shape), ("reference_weights", weights)):
                if array.size and array.dtype.kind not in "iuf":
                    raise FramesError(f"{where}: {name} must be numbers, got {array.dtype}")
            if reference.size and shape.shape != (reference.size, n_dims):
                raise FramesError(
                    f"{where}: reference_shape must have shape ({reference.size}, {n_dims}), got {shape.shape}"
                )
            if weights.shape != reference.shape:
                raise FramesError(f"{where}: {weights.size} reference_weights for {reference.size} reference_markers")
            if residual.shape != (n_frames,):
                raise FramesError(f"{where}: reference_residual_mm must have shape ({n_frames},), got {residual.shape}")
            values.update(
                alignment_method=str(np.asarray(self.alignment_method)),
                reference_markers=reference,
                reference_shape=shape,
                reference_weights=weights,
                reference_residual_mm=residual,
            )
        for name, value in values.items():
            object.__setattr__(self, name, value)

    @property
    def n_frames(self) -> int:
        """Number of frames, ``coords.shape[0]``."""
        return int(self.coords.shape[0])

    @property
    def n_dims(self) -> int:
        """Coordinates per marker, ``coords.shape[2]``: 3, or 2 for midsagittal data."""
        return int(self.coords.shape[2])

    @property
    def marker_names(self) -> list[str]:
        """``markers`` as a list of str."""
        return self.markers.tolist()

    def aligned(
        self,
        coords: np.ndarray,
        *,
        method: str,
        reference_markers: Sequence[str],
        reference_shape: np.ndarray,
        weights: Mapping[str, float],
        residual_mm: np.ndarray,
    ) -> Frames:
        """These frames with head motion removed, as the aligned frames file holds them.

        Parameters
        ----------
        coords : ndarray, shape (n_frames, n_markers, n_dims)
            The aligned coordinates, mm.
        method : str
            The alignment method.
        reference_markers : sequence of str
            The head reference markers.
        reference_shape : ndarray, shape (n_reference, n_dims)
            The configuration the reference markers were fitted onto.
        weights : mapping of marker name to float
            Weights of reference markers; a marker without one gets NaN.
        residual_mm : ndarray, shape (n_frames,)
            Per frame, the RMS distance of the reference markers after the fit.

        Returns
        -------
        Frames
            The same markers, utterances, frame indices and rate; ``recording_axes`` is
            not carried over (the aligned coordinates are no longer in the recording's axes).
        """
        return Frames(
            coords=coords,
            markers=self.markers,
            utterance=self.utterance,
            frame=self.frame,
            rate_hz=self.rate_hz,
            alignment_method=method,
            reference_markers=np.asarray(list(reference_markers), dtype=str),
            reference_shape=reference_shape,
            reference_weights=np.array([weights.get(name, np.nan) for name in reference_markers]),
            reference_residual_mm=residual_mm,
        )

    def _arrays(self) -> dict[str, np.ndarray]:
        # The order of the file's entries, which fixes its bytes.
        order = ("coords", "markers", "utterance", "frame", *ALIGNMENT, "rate_hz", "recording_axes")
        return {name: np.asarray(getattr(self, name)) for name in order if getattr(self, name) is not None}

    def save(self, path: str | os.PathLike) -> None:
        """Write the frames file ``path`` atomically (temporary name, then rename)."""
        with atomic_path(path) as temporary:
            with open(temporary, "wb") as stream:
                np.savez(stream, **self._arrays())

    @classmethod
    def load(cls, path: str | os.PathLike) -> Frames:
        """Read a frames file written by :meth:`save`.

        Raises
        ------
        FramesError
            If the file does not exist, is not an NPZ file, lacks one of the arrays every
            frames file has, has arrays this contract does not know, or does not hold to it.
        """
        path = Path(path)
        known = {field.name for field in fields(cls)} - {"source"}
        try:
            with np.load(path, allow_pickle=False) as data:
                unknown = sorted(set(data.files) - known)
                if unknown:
                    raise FramesError(f"{path}: not a frames file: unknown arrays {unknown}")
                arrays = {key: data[key] for key in data.files}
        except FileNotFoundError:
            raise FramesError(f"{path}: no such frames file") from None
        except FramesError:
            raise
        except (OSError, ValueError, EOFError, zipfile.BadZipFile) as error:
            raise FramesError(f"{path}: not a readable frames file ({error})") from None
        missing = [key for key in REQUIRED if key not in arrays]
        if missing:
            raise FramesError(f"{path}: frames file lacks the arrays {missing}")
        if "rate_hz" in arrays:
            arrays["rate_hz"] = float(arrays["rate_hz"])
        if "alignment_method" in arrays:
            arrays["alignment_method"] = str(arrays["alignment_method"])
        return cls(**arrays, source=str(path))
