"""A simulated speaker: the default corpus of the workflow.

Simulates an optical motion-capture session of one German speaker producing
symmetric vowel-consonant-vowel utterances (``"a-sh-a"``), with known latent
articulators, written like a Vicon session: 30 facial markers, 100 Hz, head motion,
marker noise, short occlusion gaps everywhere, three badly tracked markers, and long
gaps in every utterance outside the study's 27 reliable VCVs.

Coordinates
-----------
Millimetres. The *face frame* has its origin at the nose root (marker NSR), x
lateral (+ towards the speaker's left), y anterior (+ out of the face), z vertical
(+ up). The *lab frame* has the same axes; the face sits near ``FACE_ORIGIN_MM``::

    p_lab(t) = R(t) @ p_face(t) + FACE_ORIGIN_MM + T(t)
    R(t) = scipy.spatial.transform.Rotation.from_euler(
        "xyz", [head_rx, head_ry, head_rz], degrees=True)   # extrinsic x, then y, then z
    T(t) = [head_tx, head_ty, head_tz]

so the head rotates about the nose root. The head pose per frame is part of the
ground truth (:attr:`Corpus.truth`).

Articulatory model
------------------
:func:`articulate` maps the seven articulators to face-frame marker positions.
Soft-tissue displacements (lip rounding, lip aperture, lip raise, tongue root, the
cheek bulge) are added to the neutral face, then the jaw-borne points are moved by
the jaw: a rotation by ``-jaw_open`` about the lateral condyle axis (the line along x
through ``CONDYLE_AXIS_POINT``) followed by the translation
``(jaw_shift, jaw_protrusion, 0)``, blended per marker by its jaw weight (1 for
chin, jaw line, lower lip and under-chin, < 1 for mouth corners and lower cheeks).
Jaw-borne points thus move on arcs, not lines.

Speakers
--------
:data:`SPEAKERS` names two. ``"easy"`` is the articulatory model alone plus white marker
noise (the simulator's data before speakers were named, number for number).
``"calibrated"`` is shaped like the paper's data (docs/simulated-speaker.md): its
articulators other than jaw opening reach further from rest, and the face carries
soft-tissue motion that no articulator explains (:class:`SkinMotion`) and slow jitter of
each marker on the skin. The truth table holds the articulators only; the skin motion and
jitter are, like the noise, what a model of the articulators cannot explain.

Randomness
----------
Every utterance has its own random streams, derived from
``numpy.random.SeedSequence(seed, spawn_key=(zlib.crc32(utterance_id),))``, so an
utterance's data do not depend on which other utterances are simulated.

The module runs past 600 lines because the face model, the speakers and the corpus are one
simulation whose tables (markers, targets, gaps) are read side by side.
"""

from __future__ import annotations

import os
import zlib
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.ndimage import gaussian_filter1d
from scipy.spatial.transform import Rotation

from .files import write_text
from .io import write_c3d
from .recording import Recording

__all__ = [
    "ARTICULATORS",
    "BAD_MARKERS",
    "CONDYLE_AXIS_POINT",
    "CONSONANTS",
    "Corpus",
    "FACE_ORIGIN_MM",
    "HEAD_POSE_COLUMNS",
    "MARKERS",
    "NEUTRAL_FACE",
    "REFERENCE_MARKERS",
    "RELIABLE_CONSONANTS",
    "RELIABLE_VOWELS",
    "REST_POSE",
    "SPEAKERS",
    "SkinMotion",
    "Speaker",
    "VOWELS",
    "articulate",
    "articulator_variance",
    "simulate_corpus",
    "utterance_ids",
    "write_corpus",
]

# --------------------------------------------------------------------------- markers

#: Neutral marker positions in the face frame (mm; origin at the nose root, x to the
#: speaker's left, y forward, z up), jaw closed and lips lightly closed.
NEUTRAL_FACE: dict[str, tuple[float, float, float]] = {
    # head, rigid with the skull
    "RTMP": (-70.0, -55.0, 10.0),
    "LTMP": (70.0, -55.0, 10.0),
    "FHC": (0.0, -6.0, 48.0),
    "NSR": (0.0, 0.0, 0.0),
    "RFH": (-35.0, -16.0, 40.0),
    "LFH": (35.0, -16.0, 40.0),
    # nose
    "NTIP": (0.0, 26.0, -42.0),
    "RNOS": (-16.0, 10.0, -48.0),
    "LNOS": (16.0, 10.0, -48.0),
    # cheeks: upper over the cheekbone, lower over the buccal region
    "RCHK": (-46.0, -8.0, -32.0),
    "LCHK": (46.0, -8.0, -32.0),
    "RCHL": (-44.0, -10.0, -70.0),
    "LCHL": (44.0, -10.0, -70.0),
    # lips
    "ULC": (0.0, 16.0, -64.0),
    "ULR": (-12.0, 12.0, -66.0),
    "ULL": (12.0, 12.0, -66.0),
    "LLC": (0.0, 14.0, -78.0),
    "LLR": (-12.0, 10.0, -77.0),
    "LLL": (12.0, 10.0, -77.0),
    # mouth corners
    "RMC": (-25.0, 2.0, -72.0),
    "LMC": (25.0, 2.0, -72.0),
    # chin
    "CHN": (0.0, 16.0, -98.0),
    "RCHN": (-18.0, 9.0, -95.0),
    "LCHN": (18.0, 9.0, -95.0),
    # jaw line: mid and angle (gonion)
    "RJAW": (-44.0, -32.0, -96.0),
    "LJAW": (44.0, -32.0, -96.0),
    "RJWA": (-52.0, -72.0, -82.0),
    "LJWA": (52.0, -72.0, -82.0),
    # under the chin
    "SUB1": (0.0, 0.0, -112.0),
    "SUB2": (0.0, -28.0, -108.0),
}

#: The 30 marker labels, in the order of the recordings' marker axis.
MARKERS: tuple[str, ...] = tuple(NEUTRAL_FACE)

#: Markers rigid with the skull that the workflow aligns heads on.
REFERENCE_MARKERS: tuple[str, ...] = ("RTMP", "LTMP", "FHC", "NSR")

#: The three badly tracked markers (long gaps in most utterances).
BAD_MARKERS: tuple[str, ...] = ("RFH", "LNOS", "RJWA")

#: Where the face frame origin (the nose root) sits in the lab, mm.
FACE_ORIGIN_MM: tuple[float, float, float] = (0.0, 0.0, 1600.0)

#: A point of the jaw's rotation axis, which runs along x (through both condyles,
#: in front of the ears): 85 mm behind and 35 mm below the nose root.
CONDYLE_AXIS_POINT: tuple[float, float, float] = (0.0, -85.0, -35.0)

# ------------------------------------------------------------------------ corpus

VOWELS: tuple[str, ...] = ("a", "e", "i", "o", "u")
CONSONANTS: tuple[str, ...] = (
    "p", "b", "t", "d", "k", "g", "f", "v", "s", "z",
    "sh", "ch", "x", "h", "m", "n", "ng", "l", "r", "j",
)  # fmt: skip
RELIABLE_VOWELS: tuple[str, ...] = ("a", "i", "u")
RELIABLE_CONSONANTS: tuple[str, ...] = ("d", "g", "j", "l", "p", "r", "sh", "v", "z")

#: Latent articulators, in the column order of :func:`articulate`'s input.
ARTICULATORS: tuple[str, ...] = (
    "jaw_open",  # degrees, rotation about the condyle axis
    "jaw_protrusion",  # mm along y
    "jaw_shift",  # mm along x
    "lip_round",  # -1 spread ... +1 round
    "lip_aperture",  # mm beyond the jaw, < 0 pressed
    "lip_raise",  # mm, upper lip up
    "tongue_root",  # mm, skin under the chin up and forward
)

#: Head pose columns of the truth table: rotation (deg) and translation (mm).
HEAD_POSE_COLUMNS: tuple[str, ...] = ("head_rx", "head_ry", "head_rz", "head_tx", "head_ty", "head_tz")

#: The articulators at rest (before and after each utterance).
REST_POSE: dict[str, float] = {
    "jaw_open": 1.0,
    "jaw_protrusion": 0.0,
    "jaw_shift": 0.0,
    "lip_round": 0.0,
    "lip_aperture": 0.0,
    "lip_raise": 0.0,
    "tongue_root": 0.0,
}

#: Vowel targets (long vowels), one value per articulator (jaw_shift: rest value).
VOWEL_TARGETS: dict[str, dict[str, float]] = {
    # a: open jaw, neutral lips, low/back tongue root
    "a": dict(jaw_open=8.4, jaw_protrusion=-0.51, lip_round=0.0, lip_aperture=3.0, lip_raise=0.2, tongue_root=-1.0),
    "e": dict(jaw_open=4.9, jaw_protrusion=0.51, lip_round=-0.5, lip_aperture=1.8, lip_raise=0.6, tongue_root=1.2),
    # i: close jaw, spread lips, high/front tongue root
    "i": dict(jaw_open=2.45, jaw_protrusion=0.85, lip_round=-0.55, lip_aperture=2.25, lip_raise=0.6, tongue_root=1.5),
    "o": dict(jaw_open=5.6, jaw_protrusion=0.0, lip_round=0.7, lip_aperture=0.75, lip_raise=0.2, tongue_root=-1.0),
    # u: close-mid jaw, rounded protruded lips, back tongue root
    "u": dict(jaw_open=3.5, jaw_protrusion=1.01, lip_round=1.0, lip_aperture=-0.45, lip_raise=0.2, tongue_root=-0.5),
}  # fmt: skip

#: Consonant targets: articulator -> (target, weight). An articulator the consonant
#: does not constrain (weight 0, or absent) keeps the vowel's value; otherwise the
#: consonant value is ``weight * target + (1 - weight) * vowel``.
CONSONANT_TARGETS: dict[str, dict[str, tuple[float, float]]] = {
    # bilabial stops and nasal: lips pressed, jaw fairly closed
    "p": dict(jaw_open=(2.1, 0.7), lip_aperture=(-6.0, 1.0), lip_round=(0.0, 0.3)),
    "b": dict(jaw_open=(2.45, 0.65), lip_aperture=(-5.7, 1.0), lip_round=(0.0, 0.3)),
    "m": dict(jaw_open=(2.45, 0.6), lip_aperture=(-5.7, 1.0), lip_round=(0.0, 0.3)),
    # labiodentals: lower lip to the upper teeth, jaw back, upper lip up
    "f": dict(jaw_open=(2.1, 0.7), jaw_protrusion=(-4.23, 0.75), lip_aperture=(-4.8, 0.9),
              lip_raise=(1.5, 0.8), lip_round=(-0.3, 0.4)),
    "v": dict(jaw_open=(2.45, 0.65), jaw_protrusion=(-3.89, 0.75), lip_aperture=(-4.5, 0.9),
              lip_raise=(1.3, 0.8), lip_round=(-0.3, 0.4)),
    # alveolars: jaw high; sibilants with the jaw forward
    "t": dict(jaw_open=(1.4, 0.8), jaw_protrusion=(1.35, 0.4), tongue_root=(1.5, 0.4)),
    "d": dict(jaw_open=(1.75, 0.75), jaw_protrusion=(1.35, 0.4), tongue_root=(1.5, 0.4)),
    "n": dict(jaw_open=(2.1, 0.7), tongue_root=(1.5, 0.4)),
    "l": dict(jaw_open=(2.1, 0.6), tongue_root=(1.5, 0.5)),
    "s": dict(jaw_open=(1.05, 0.9), jaw_protrusion=(4.73, 0.8), lip_round=(-0.4, 0.5),
              lip_aperture=(0.75, 0.3), tongue_root=(1.0, 0.3)),
    "z": dict(jaw_open=(1.4, 0.85), jaw_protrusion=(4.23, 0.75), lip_round=(-0.4, 0.5),
              lip_aperture=(0.75, 0.3), tongue_root=(1.0, 0.3)),
    # postalveolar: lips rounded and protruded, jaw high
    "sh": dict(jaw_open=(1.4, 0.85), jaw_protrusion=(3.72, 0.65), lip_round=(1.0, 0.9),
               lip_aperture=(1.5, 0.5), lip_raise=(1.0, 0.6), tongue_root=(3.0, 0.7)),
    # palatals: tongue root high and front, lips spread
    "ch": dict(jaw_open=(1.75, 0.7), lip_round=(-0.7, 0.6), tongue_root=(3.5, 0.85)),
    "j": dict(jaw_open=(2.1, 0.6), lip_round=(-0.6, 0.15), tongue_root=(3.5, 0.85)),
    # velars: tongue back
    "k": dict(jaw_open=(2.45, 0.6), tongue_root=(-2.5, 0.7)),
    "g": dict(jaw_open=(2.8, 0.55), tongue_root=(-2.5, 0.7)),
    "ng": dict(jaw_open=(2.8, 0.5), tongue_root=(-2.5, 0.7)),
    "x": dict(jaw_open=(3.15, 0.5), tongue_root=(-3.0, 0.75)),
    # uvular r: tongue root back
    "r": dict(jaw_open=(3.5, 0.4), tongue_root=(-3.5, 0.8)),
    # glottal: the vowel's posture, lips slightly open
    "h": dict(lip_aperture=(1.5, 0.2)),
}  # fmt: skip

#: Extra consonant duration by manner (s) on top of the common jitter.
_CONSONANT_EXTRA_S = {
    **dict.fromkeys(("p", "b", "t", "d", "k", "g"), 0.0),
    **dict.fromkeys(("f", "v", "s", "z", "sh", "ch", "x", "h"), 0.03),
    **dict.fromkeys(("m", "n", "ng", "l", "r", "j"), -0.02),
}

#: Per-token perturbation of each segment target (sd, articulator units); the
#: token variation is the only source of jaw_shift.
_TOKEN_SD = dict(
    jaw_open=0.56, jaw_protrusion=1.01, jaw_shift=0.55, lip_round=0.12,
    lip_aperture=1.65, lip_raise=0.3, tongue_root=0.8,
)  # fmt: skip
#: Per-utterance posture offset shared by all segments of a take, rest included (sd).
_UTTERANCE_OFFSET_SD = dict(
    jaw_open=0.0, jaw_protrusion=0.85, jaw_shift=0.0, lip_round=0.15,
    lip_aperture=1.35, lip_raise=0.2, tongue_root=1.1,
)  # fmt: skip
#: Segment targets are clipped to these ranges (articulator units).
_TARGET_LIMITS = dict(
    jaw_open=(0.0, 11.0), jaw_protrusion=(-5.0, 5.0), jaw_shift=(-2.5, 2.5), lip_round=(-1.2, 1.2),
    lip_aperture=(-7.0, 7.0), lip_raise=(0.0, 2.0), tongue_root=(-5.0, 5.0),
)  # fmt: skip
#: Smoothing of the piecewise targets: Gaussian kernel sd per articulator (s).
_SMOOTHING_S = dict(
    jaw_open=0.05, jaw_protrusion=0.06, jaw_shift=0.08, lip_round=0.05,
    lip_aperture=0.03, lip_raise=0.05, tongue_root=0.055,
)  # fmt: skip
#: Segment durations (s): uniform ranges for rest, V, C, V, rest.
_DURATIONS_S = ((0.32, 0.44), (0.48, 0.60), (0.18, 0.28), (0.48, 0.60), (0.36, 0.48))

#: Head motion: sd of the per-utterance offset and of the slow drift, soft limit.
_HEAD_ROTATION_DEG = dict(offset=1.3, drift=0.8, limit=4.0)
_HEAD_TRANSLATION_MM = dict(offset=3.0, drift=1.5, limit=8.0)
_HEAD_DRIFT_SMOOTHING_S = 0.4

#: Occlusion gaps (frames).
_EDGE_FRAMES = 3  # no gap touches the first or last 3 frames
_MIN_GAP_SEPARATION = 5  # at least 5 valid frames between two gaps of a marker
_SHORT_GAPS_PER_MARKER = (1, 3)
_SHORT_GAP_FRAMES = (1, 5)
_BAD_MARKER_LONG_GAP_PROBABILITY = 0.95
_BAD_MARKER_LONG_GAP_FRAMES = (40, 80)
_UNRELIABLE_LONG_GAP_MARKERS = (3, 5)
_UNRELIABLE_LONG_GAP_FRAMES = (30, 60)


# ------------------------------------------------------------------ face model


def _marker_table(entries: dict[str, Sequence[float]]) -> np.ndarray:
    """Per-marker 3-vectors as an array of shape (n_markers, 3), zero where absent."""
    table = np.zeros((len(MARKERS), 3))
    for label, vector in entries.items():
        table[MARKERS.index(label)] = vector
    return table


def _mirror(right: str, left: str, vector_right: Sequence[float]) -> dict[str, tuple[float, ...]]:
    """The same displacement for a right/left pair, with x mirrored."""
    x, y, z = vector_right
    return {right: (x, y, z), left: (-x, y, z)}


_NEUTRAL = np.array([NEUTRAL_FACE[label] for label in MARKERS])
_CONDYLE = np.array(CONDYLE_AXIS_POINT)

#: Share of the jaw motion each marker follows.
_JAW_WEIGHT = np.array([
    {
        "CHN": 1.0, "RCHN": 1.0, "LCHN": 1.0, "RJAW": 1.0, "LJAW": 1.0, "RJWA": 1.0, "LJWA": 1.0,
        "LLC": 1.0, "LLR": 1.0, "LLL": 1.0, "SUB1": 1.0, "SUB2": 1.0,
        "RMC": 0.5, "LMC": 0.5, "RCHL": 0.45, "LCHL": 0.45, "RCHK": 0.04, "LCHK": 0.04,
    }.get(label, 0.0)
    for label in MARKERS
])  # fmt: skip

# lip_round r: displacement r * _ROUND_LINEAR + r**2 * _ROUND_QUADRATIC (mm). Corners move
# medially and forward on a curved path; lips protrude and narrow.
_ROUND_LINEAR = _marker_table({
    **_mirror("RMC", "LMC", (6.0, 3.0, 0.0)),
    "ULC": (0.0, 4.8, 0.0), "LLC": (0.0, 4.8, 0.0),
    **_mirror("ULR", "ULL", (2.4, 4.2, 0.0)),
    **_mirror("LLR", "LLL", (2.4, 4.2, 0.0)),
    **_mirror("RCHL", "LCHL", (1.0, 0.6, 0.0)),
})  # fmt: skip
_ROUND_QUADRATIC = _marker_table({
    **_mirror("RMC", "LMC", (0.0, 1.5, -0.8)),
    **_mirror("ULR", "ULL", (0.0, 0.5, 0.0)),
    **_mirror("LLR", "LLL", (0.0, 0.5, 0.0)),
})  # fmt: skip
# lip_aperture a (mm): upper lip up, lower lip down by half each (in the jaw frame).
_APERTURE = _marker_table({
    "ULC": (0.0, 0.0, 0.5), "ULR": (0.0, 0.0, 0.4), "ULL": (0.0, 0.0, 0.4),
    "LLC": (0.0, 0.0, -0.5), "LLR": (0.0, 0.0, -0.4), "LLL": (0.0, 0.0, -0.4),
    "RMC": (0.0, 0.0, -0.05), "LMC": (0.0, 0.0, -0.05),
})  # fmt: skip
# lip_raise h (mm): upper lip up, nostril wings slightly.
_RAISE = _marker_table({
    "ULC": (0.0, 0.2, 1.0), "ULR": (0.0, 0.2, 0.8), "ULL": (0.0, 0.2, 0.8),
    "RNOS": (0.0, 0.0, 0.3), "LNOS": (0.0, 0.0, 0.3), "NTIP": (0.0, 0.0, 0.05),
})  # fmt: skip
# tongue_root t (mm): skin under the chin up and forward, weaker at the chin.
_TONGUE = _marker_table({
    "SUB1": (0.0, 0.8, 1.05), "SUB2": (0.0, 1.2, 0.8),
    "CHN": (0.0, 0.0, 0.05), "RCHN": (0.0, 0.0, 0.05), "LCHN": (0.0, 0.0, 0.05),
})  # fmt: skip
# Lower cheeks bulge outward with the square of the jaw opening (mm per deg**2).
_BULGE = _marker_table(_mirror("RCHL", "LCHL", (-0.04, 0.0, 0.0)))


def articulate(articulators: np.ndarray) -> np.ndarray:
    """Face-frame marker positions for given articulator values.

    Parameters
    ----------
    articulators : array_like, shape (n_frames, 7) or (7,)
        Values of :data:`ARTICULATORS` in that order: jaw_open (deg), jaw_protrusion
        (mm), jaw_shift (mm), lip_round (-1 spread ... +1 round), lip_aperture (mm),
        lip_raise (mm), tongue_root (mm).

    Returns
    -------
    coords : ndarray, shape (n_frames, 30, 3) or (30, 3)
        Marker positions in the face frame (mm), markers in :data:`MARKERS` order,
        without head motion or noise.

    Notes
    -----
    ``q = neutral + r*L + r**2*Q + a*A + h*H + t*T + jaw_open**2 * B`` (soft tissue),
    then ``p = q + w * (J(q) - q)`` with the jaw transform
    ``J(q) = c + R_x(-jaw_open) (q - c) + (jaw_shift, jaw_protrusion, 0)``, ``c`` the
    condyle axis point and ``w`` the marker's jaw weight.
    """
    values = np.asarray(articulators, dtype=np.float64)
    single = values.ndim == 1
    values = np.atleast_2d(values)
    if values.ndim != 2 or values.shape[1] != len(ARTICULATORS):
        raise ValueError(
            f"articulate: articulators must have shape (n_frames, {len(ARTICULATORS)}) with columns "
            f"{', '.join(ARTICULATORS)}; got shape {np.shape(articulators)}"
        )
    jaw_open, protrusion, shift, rounding, aperture, raising, tongue = (values[:, [k]] for k in range(7))
    # (n_frames, 1) columns broadcast against (n_markers, 3) tables after adding an axis
    soft = (
        rounding[:, :, None] * _ROUND_LINEAR
        + (rounding**2)[:, :, None] * _ROUND_QUADRATIC
        + aperture[:, :, None] * _APERTURE
        + raising[:, :, None] * _RAISE
        + tongue[:, :, None] * _TONGUE
        + (jaw_open**2)[:, :, None] * _BULGE
    )
    q = _NEUTRAL + soft  # (n_frames, n_markers, 3)
    angle = np.deg2rad(jaw_open)[:, :, None]  # (n_frames, 1, 1)
    relative = q - _CONDYLE
    y, z = relative[..., 1:2], relative[..., 2:3]
    jaw = (
        np.concatenate(
            [
                relative[..., 0:1] + shift[:, :, None],
                y * np.cos(angle) + z * np.sin(angle) + protrusion[:, :, None],
                -y * np.sin(angle) + z * np.cos(angle),
            ],
            axis=-1,
        )
        + _CONDYLE
    )
    coords = q + _JAW_WEIGHT[None, :, None] * (jaw - q)
    return coords[0] if single else coords


def articulator_variance(truth: pd.DataFrame, *, utterances: Iterable[str] | None = None) -> pd.Series:
    """Marker-coordinate variance that each articulator produces on its own.

    For each articulator, the face is articulated (:func:`articulate`) with that
    articulator following its truth trajectory and all others at :data:`REST_POSE`;
    the variance over frames of every marker coordinate is summed over the 90
    coordinates. ``"all"`` is the same with every articulator moving.

    Parameters
    ----------
    truth : DataFrame
        The truth table of a :class:`Corpus` (columns ``utterance`` and
        :data:`ARTICULATORS`).
    utterances : iterable of str, optional
        Only these utterances' frames (default: all).

    Returns
    -------
    Series
        Index :data:`ARTICULATORS` and ``"all"``, values in mm**2.
    """
    missing = [name for name in ("utterance", *ARTICULATORS) if name not in truth.columns]
    if missing:
        raise ValueError(f"articulator_variance: truth lacks columns {missing}")
    if utterances is not None:
        wanted = list(utterances)
        unknown = sorted(set(wanted) - set(truth["utterance"]))
        if unknown:
            raise ValueError(f"articulator_variance: utterances not in truth: {unknown}")
        truth = truth[truth["utterance"].isin(wanted)]
    values = truth[list(ARTICULATORS)].to_numpy(dtype=np.float64)
    rest = np.array([REST_POSE[name] for name in ARTICULATORS])
    variance = {}
    for k, name in enumerate(ARTICULATORS):
        alone = np.broadcast_to(rest, values.shape).copy()
        alone[:, k] = values[:, k]
        variance[name] = float(articulate(alone).reshape(len(values), -1).var(axis=0).sum())
    variance["all"] = float(articulate(values).reshape(len(values), -1).var(axis=0).sum())
    return pd.Series(variance, name="variance_mm2")


# --------------------------------------------------------------------- speakers


@dataclass(frozen=True, eq=False)
class SkinMotion:
    """Soft-tissue motion of the face that no articulator explains.

    A random displacement field over the face that takes a new shape every ``hold_s`` seconds
    (drawn uniformly in that range) and that the markers follow smoothly (a Gaussian kernel
    of sd ``smoothing_s``). Each shape is a draw of a Gaussian process over the neutral face:
    two markers a distance ``d`` apart move alike with correlation
    ``exp(-d**2 / (2 * correlation_mm**2))``, and marker ``m`` moves along axis ``a`` with sd
    ``amplitude_mm[a] * mobility[m]``. Markers over bone (temples, nose root) have a low
    mobility, the lips and lower cheeks 1; the head reference markers' small share is the
    skin sliding that leaves a residual after head alignment.

    Attributes
    ----------
    amplitude_mm : tuple of 3 floats, sd along x, y, z of a marker of mobility 1 (mm)
    correlation_mm : float, distance over which markers move alike (mm)
    hold_s : tuple (low, high), how long a shape holds (s)
    smoothing_s : float, sd of the Gaussian kernel of the transitions (s)
    mobility : mapping of marker -> share of the amplitude (0 ... 1), every marker
    """

    amplitude_mm: tuple[float, float, float]
    correlation_mm: float
    hold_s: tuple[float, float]
    smoothing_s: float
    mobility: dict[str, float]

    def factor(self) -> np.ndarray:
        """``F`` of shape (n_markers, n_markers) with ``F @ F.T`` the markers' covariance for one axis
        at unit amplitude (mobility times the correlation by distance)."""
        mobility = np.array([self.mobility[label] for label in MARKERS])
        distance = np.linalg.norm(_NEUTRAL[:, None, :] - _NEUTRAL[None, :, :], axis=2)
        covariance = np.outer(mobility, mobility) * np.exp(-(distance**2) / (2.0 * self.correlation_mm**2))
        eigenvalues, eigenvectors = np.linalg.eigh(covariance)
        # the kernel matrix is positive semi-definite; clip rounding below zero
        return eigenvectors * np.sqrt(np.clip(eigenvalues, 0.0, None))


@dataclass(frozen=True, eq=False)
class Speaker:
    """How one simulated speaker differs from the articulatory model alone.

    Attributes
    ----------
    name : str, the key in :data:`SPEAKERS` (config ``simulation.speaker``)
    description : str, one sentence
    articulator_range : mapping of articulator -> factor; each segment target of that
        articulator lies that many times as far from :data:`REST_POSE` (before the targets
        are clipped to their physiological limits); absent articulators keep their range
    skin : SkinMotion or None, soft-tissue motion the articulators do not explain
    wobble_mm : float, sd of each marker's own slow jitter on the skin, per coordinate (mm):
        marker noise correlated in time, independent between markers
    wobble_smoothing_s : float, sd of the Gaussian kernel that makes the jitter slow (s)
    """

    name: str
    description: str
    articulator_range: dict[str, float] = field(default_factory=dict)
    skin: SkinMotion | None = None
    wobble_mm: float = 0.0
    wobble_smoothing_s: float = 0.0


#: Share of the skin motion each marker takes: little over bone, most around the mouth.
_SKIN_MOBILITY = {
    "RTMP": 0.1, "LTMP": 0.1, "FHC": 0.15, "NSR": 0.05, "RFH": 0.3, "LFH": 0.3,
    "NTIP": 0.3, "RNOS": 0.5, "LNOS": 0.5, "RCHK": 0.6, "LCHK": 0.6, "RCHL": 1.0, "LCHL": 1.0,
    "ULC": 1.0, "ULR": 1.0, "ULL": 1.0, "LLC": 1.0, "LLR": 1.0, "LLL": 1.0, "RMC": 1.0, "LMC": 1.0,
    "CHN": 0.7, "RCHN": 0.7, "LCHN": 0.7, "RJAW": 0.5, "LJAW": 0.5, "RJWA": 0.4, "LJWA": 0.4,
    "SUB1": 0.8, "SUB2": 0.8,
}  # fmt: skip

#: The simulated speakers, by name.
SPEAKERS: dict[str, Speaker] = {
    "easy": Speaker(
        name="easy",
        description=(
            "The articulatory model alone, plus white marker noise: seven articulators explain "
            "nearly all the variance (plain PCA reaches 99 % at six components)."
        ),
    ),
    "calibrated": Speaker(
        name="calibrated",
        description=(
            "Shaped like the paper's data (plain PCA's share of the remaining variance per "
            "component near Figure 6's 60, 60, 34, 25, 25, 25 %): wider articulator ranges (all "
            "but jaw opening), soft-tissue motion no articulator explains and slow marker jitter."
        ),
        articulator_range={
            "lip_round": 1.25,
            "jaw_protrusion": 1.4,
            "tongue_root": 1.8,
            "lip_aperture": 1.8,
            "jaw_shift": 1.8,
            "lip_raise": 1.8,
        },
        skin=SkinMotion(
            amplitude_mm=(0.9, 0.75, 1.2),
            correlation_mm=25.0,
            hold_s=(0.15, 0.35),
            smoothing_s=0.05,
            mobility=_SKIN_MOBILITY,
        ),
        wobble_mm=0.1,
        wobble_smoothing_s=0.03,
    ),
}


def _skin_displacement(n_frames: int, rate_hz: float, skin: SkinMotion, skin_rng) -> np.ndarray:
    """Face-frame displacement by the skin motion, shape (n_frames, n_markers, 3), mm."""
    holds = []
    while sum(holds) < n_frames:
        holds.append(max(1, int(round(skin_rng.uniform(*skin.hold_s) * rate_hz))))
    draws = skin_rng.normal(0.0, 1.0, size=(len(holds), len(MARKERS), 3))
    shapes = np.einsum("mj,sja->sma", skin.factor(), draws) * np.asarray(skin.amplitude_mm)
    targets = np.repeat(shapes, holds, axis=0)[:n_frames]
    return gaussian_filter1d(targets, sigma=skin.smoothing_s * rate_hz, axis=0, mode="nearest")


def _wobble(n_frames: int, rate_hz: float, sd_mm: float, smoothing_s: float, wobble_rng) -> np.ndarray:
    """Slow independent jitter of every marker coordinate, shape (n_frames, n_markers, 3), mm."""
    sigma = smoothing_s * rate_hz
    if sigma == 0:
        return wobble_rng.normal(0.0, sd_mm, size=(n_frames, len(MARKERS), 3))
    pad = int(np.ceil(4 * sigma))
    white = wobble_rng.normal(0.0, 1.0, size=(n_frames + 2 * pad, len(MARKERS), 3))
    slow = gaussian_filter1d(white, sigma=sigma, axis=0, mode="nearest")[pad : pad + n_frames]
    # the kernel's energy sets the filtered sd; dividing by it keeps the jitter's sd at sd_mm
    impulse = np.zeros(2 * pad + 1)
    impulse[pad] = 1.0
    energy = float(np.sum(gaussian_filter1d(impulse, sigma=sigma, mode="constant") ** 2))
    return slow / np.sqrt(energy) * sd_mm


# ---------------------------------------------------------------------- corpus


@dataclass(eq=False)
class Corpus:
    """A simulated session.

    Attributes
    ----------
    recordings : dict of str to Recording
        Utterance id -> recording (lab frame, mm, NaN in gaps), in
        :func:`utterance_ids` order; markers are :data:`MARKERS`.
    truth : DataFrame
        One row per frame of every utterance: ``utterance``, ``frame`` (0-based),
        the :data:`ARTICULATORS` and the head pose :data:`HEAD_POSE_COLUMNS`
        (rotation in degrees, translation in mm; see the module docstring).
    reliable : tuple of str
        Ids of the utterances simulated as reliable (only short gaps outside the
        badly tracked markers), in corpus order.
    """

    recordings: dict[str, Recording]
    truth: pd.DataFrame
    reliable: tuple[str, ...] = field(default=())


def utterance_ids(vowels: Iterable[str], consonants: Iterable[str]) -> list[str]:
    """Utterance ids ``f"{v}-{c}-{v}"``, vowel-major: for v in vowels, for c in consonants."""
    consonants = list(consonants)
    return [f"{vowel}-{consonant}-{vowel}" for vowel in vowels for consonant in consonants]


def _check_labels(name: str, labels, valid: Sequence[str], kind: str) -> tuple[str, ...]:
    if isinstance(labels, str) or not isinstance(labels, Iterable):
        raise ValueError(f"{name} must be a sequence of {kind} labels such as {list(valid)}, got {labels!r}")
    labels = tuple(labels)
    for label in labels:
        if label not in valid:
            raise ValueError(f"{name}: unknown {kind} {label!r} (valid {kind}s are: {', '.join(valid)})")
    repeated = sorted({label for label in labels if labels.count(label) > 1})
    if repeated:
        raise ValueError(f"{name}: {kind}s given more than once: {', '.join(repeated)}")
    return labels


def _check_arguments(seed, vowels, consonants, reliable_vowels, reliable_consonants, rate_hz, noise_mm):
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    vowels = _check_labels("vowels", vowels, VOWELS, "vowel")
    consonants = _check_labels("consonants", consonants, CONSONANTS, "consonant")
    if not vowels:
        raise ValueError(f"vowels must name at least one vowel (valid vowels are: {', '.join(VOWELS)})")
    if not consonants:
        raise ValueError(
            f"consonants must name at least one consonant (valid consonants are: {', '.join(CONSONANTS)})"
        )
    reliable_vowels = _check_labels("reliable_vowels", reliable_vowels, VOWELS, "vowel")
    reliable_consonants = _check_labels("reliable_consonants", reliable_consonants, CONSONANTS, "consonant")
    for name, chosen, pool, pool_name in (
        ("reliable_vowels", reliable_vowels, vowels, "vowels"),
        ("reliable_consonants", reliable_consonants, consonants, "consonants"),
    ):
        outside = [label for label in chosen if label not in pool]
        if outside:
            raise ValueError(
                f"{name}: {', '.join(map(repr, outside))} not among the simulated {pool_name} "
                f"({pool_name} are: {', '.join(pool)})"
            )
    try:
        rate_hz = float(rate_hz)
        noise_mm = float(noise_mm)
    except (TypeError, ValueError):
        raise ValueError(f"rate_hz and noise_mm must be numbers, got {rate_hz!r} and {noise_mm!r}") from None
    if not np.isfinite(rate_hz) or rate_hz <= 0:
        raise ValueError(f"rate_hz must be a positive number of frames per second, got {rate_hz!r}")
    if not np.isfinite(noise_mm) or noise_mm < 0:
        raise ValueError(f"noise_mm must be a non-negative number of mm, got {noise_mm!r}")
    return int(seed), vowels, consonants, reliable_vowels, reliable_consonants, rate_hz, noise_mm


def _utterance_streams(seed: int, utterance: str) -> list[np.random.Generator]:
    """Independent generators (timing, targets, head, noise, gaps, skin, wobble) of one utterance.

    Spawned children are numbered, so the first five streams are the same whether or not the
    speaker uses the last two (the easy speaker's data predate them).
    """
    root = np.random.SeedSequence(seed, spawn_key=(zlib.crc32(utterance.encode("utf-8")),))
    return [np.random.default_rng(child) for child in root.spawn(7)]


def _articulator_trajectories(
    vowel: str, consonant: str, rate_hz: float, timing_rng, target_rng, range_scale=None
):
    """Smoothed articulator trajectories, shape (n_frames, 7), of one VCV.

    ``range_scale`` (articulator -> factor, optional) moves every segment target that many
    times as far from :data:`REST_POSE` before the targets are clipped to their limits.
    """
    durations_s = [timing_rng.uniform(low, high) for low, high in _DURATIONS_S]
    durations_s[2] += _CONSONANT_EXTRA_S[consonant]
    frames = [max(1, int(round(seconds * rate_hz))) for seconds in durations_s]

    rest = np.array([REST_POSE[name] for name in ARTICULATORS])
    vowel_target = np.array([VOWEL_TARGETS[vowel].get(name, REST_POSE[name]) for name in ARTICULATORS])
    token_sd = np.array([_TOKEN_SD[name] for name in ARTICULATORS])
    offset_sd = np.array([_UTTERANCE_OFFSET_SD[name] for name in ARTICULATORS])
    # drawn in a fixed order: token perturbations of rest, V1, C, V2, rest, then the offset
    token = target_rng.normal(0.0, 1.0, size=(5, len(ARTICULATORS))) * token_sd
    offset = target_rng.normal(0.0, 1.0, size=len(ARTICULATORS)) * offset_sd
    rest_sd_factor = 0.3  # the rest posture varies less than speech targets
    vowel_tokens = vowel_target + token[[1, 3]]
    vowel_mean = vowel_tokens.mean(axis=0)
    consonant_token = vowel_mean.copy()
    for k, name in enumerate(ARTICULATORS):
        target, weight = CONSONANT_TARGETS[consonant].get(name, (0.0, 0.0))
        consonant_token[k] = weight * target + (1.0 - weight) * vowel_mean[k]
    consonant_token += token[2]
    segments = offset + np.stack(
        [
            rest + rest_sd_factor * token[0],
            vowel_tokens[0],
            consonant_token,
            vowel_tokens[1],
            rest + rest_sd_factor * token[4],
        ]
    )
    if range_scale:
        for k, name in enumerate(ARTICULATORS):
            if name in range_scale:
                segments[:, k] = rest[k] + range_scale[name] * (segments[:, k] - rest[k])
    for k, name in enumerate(ARTICULATORS):
        segments[:, k] = np.clip(segments[:, k], *_TARGET_LIMITS[name])
    targets = np.repeat(segments, frames, axis=0)  # (n_frames, 7), piecewise constant
    smooth = np.empty_like(targets)
    for k, name in enumerate(ARTICULATORS):
        smooth[:, k] = gaussian_filter1d(targets[:, k], sigma=_SMOOTHING_S[name] * rate_hz, mode="nearest")
    return smooth


def _head_pose(n_frames: int, rate_hz: float, head_rng) -> np.ndarray:
    """Smooth random head pose, shape (n_frames, 6): rx, ry, rz (deg), tx, ty, tz (mm)."""
    pose = np.empty((n_frames, 6))
    sigma = _HEAD_DRIFT_SMOOTHING_S * rate_hz
    pad = int(np.ceil(4 * sigma))
    for k in range(6):
        scale = _HEAD_ROTATION_DEG if k < 3 else _HEAD_TRANSLATION_MM
        offset = head_rng.normal(0.0, scale["offset"])
        drift = gaussian_filter1d(head_rng.normal(size=n_frames + 2 * pad), sigma=sigma)[pad:-pad]
        drift = (drift - drift.mean()) / max(drift.std(), 1e-12) * scale["drift"]
        # soft limit keeps the pose smooth while staying within +-limit
        pose[:, k] = scale["limit"] * np.tanh((offset + drift) / scale["limit"])
    return pose


def _place_gap(gaps: list[tuple[int, int]], n_frames: int, length: int, gap_rng) -> None:
    """Add one gap [start, start+length) to ``gaps`` at a random allowed position.

    Allowed: not within the first or last ``_EDGE_FRAMES`` frames and at least
    ``_MIN_GAP_SEPARATION`` valid frames away from every gap already there. Nothing
    is added when no position is allowed.
    """
    starts = np.arange(_EDGE_FRAMES, n_frames - _EDGE_FRAMES - length + 1)
    allowed = np.ones(starts.shape, dtype=bool)
    for start, stop in gaps:
        allowed &= (starts >= stop + _MIN_GAP_SEPARATION) | (starts + length + _MIN_GAP_SEPARATION <= start)
    candidates = starts[allowed]
    if candidates.size:
        start = int(gap_rng.choice(candidates))
        gaps.append((start, start + length))


def _gap_mask(n_frames: int, reliable: bool, gap_rng) -> np.ndarray:
    """Missing samples, bool array of shape (n_frames, n_markers)."""
    gaps: list[list[tuple[int, int]]] = [[] for _ in MARKERS]
    for label in BAD_MARKERS:
        if gap_rng.random() < _BAD_MARKER_LONG_GAP_PROBABILITY:
            length = int(gap_rng.integers(_BAD_MARKER_LONG_GAP_FRAMES[0], _BAD_MARKER_LONG_GAP_FRAMES[1] + 1))
            _place_gap(gaps[MARKERS.index(label)], n_frames, length, gap_rng)
    if not reliable:
        good = [label for label in MARKERS if label not in BAD_MARKERS]
        low, high = _UNRELIABLE_LONG_GAP_MARKERS
        chosen = gap_rng.choice(len(good), size=int(gap_rng.integers(low, high + 1)), replace=False)
        for index in sorted(int(i) for i in chosen):
            low_length, high_length = _UNRELIABLE_LONG_GAP_FRAMES
            length = int(gap_rng.integers(low_length, high_length + 1))
            _place_gap(gaps[MARKERS.index(good[index])], n_frames, length, gap_rng)
    for marker_gaps in gaps:
        for _ in range(int(gap_rng.integers(_SHORT_GAPS_PER_MARKER[0], _SHORT_GAPS_PER_MARKER[1] + 1))):
            length = int(gap_rng.integers(_SHORT_GAP_FRAMES[0], _SHORT_GAP_FRAMES[1] + 1))
            _place_gap(marker_gaps, n_frames, length, gap_rng)
    missing = np.zeros((n_frames, len(MARKERS)), dtype=bool)
    for m, marker_gaps in enumerate(gaps):
        for start, stop in marker_gaps:
            missing[start:stop, m] = True
    return missing


def simulate_corpus(
    *,
    seed: int = 2008,
    vowels: Sequence[str] = VOWELS,
    consonants: Sequence[str] = CONSONANTS,
    reliable_vowels: Sequence[str] = RELIABLE_VOWELS,
    reliable_consonants: Sequence[str] = RELIABLE_CONSONANTS,
    rate_hz: float = 100.0,
    noise_mm: float = 0.15,
    speaker: str = "calibrated",
) -> Corpus:
    """Simulate a motion-capture session of VCV utterances with known articulators.

    Parameters
    ----------
    seed : int, default 2008
        Non-negative seed; with the other arguments it fixes every number.
    vowels, consonants : sequence of str
        The utterances are ``f"{v}-{c}-{v}"`` for v in vowels, c in consonants
        (labels from :data:`VOWELS` and :data:`CONSONANTS`).
    reliable_vowels, reliable_consonants : sequence of str
        Utterances with a vowel and a consonant from these (subsets of ``vowels``
        and ``consonants``) are reliable: outside :data:`BAD_MARKERS` they have only
        short gaps (1-5 frames). Every other utterance has gaps of 30-60 frames in 3
        to 5 random markers outside :data:`BAD_MARKERS`.
    rate_hz : float, default 100
        Frame rate; segment durations and smoothing are set in seconds, gap lengths in
        frames.
    noise_mm : float, default 0.15
        Standard deviation of the Gaussian noise on every coordinate (mm).
    speaker : str, default "calibrated"
        A key of :data:`SPEAKERS`: ``"calibrated"``, shaped like the paper's data (wider
        articulator ranges, and soft-tissue motion and slow marker jitter that the truth
        table does not hold), or ``"easy"``, the articulatory model plus white noise.

    Returns
    -------
    Corpus
        Recordings of shape (n_frames, 30, 3) in the lab frame, the truth table
        and the reliable utterance ids.

    Raises
    ------
    ValueError
        On an unknown, repeated or misplaced label, a negative noise, a non-positive
        rate, a negative seed or an unknown speaker, before any work.
    """
    seed, vowels, consonants, reliable_vowels, reliable_consonants, rate_hz, noise_mm = _check_arguments(
        seed, vowels, consonants, reliable_vowels, reliable_consonants, rate_hz, noise_mm
    )
    if not isinstance(speaker, str) or speaker not in SPEAKERS:
        raise ValueError(f"speaker must be one of {', '.join(sorted(SPEAKERS))}, got {speaker!r}")
    profile = SPEAKERS[speaker]
    recordings: dict[str, Recording] = {}
    tables: list[pd.DataFrame] = []
    reliable_ids: list[str] = []
    origin = np.array(FACE_ORIGIN_MM)
    for vowel in vowels:
        for consonant in consonants:
            utterance = f"{vowel}-{consonant}-{vowel}"
            reliable = vowel in reliable_vowels and consonant in reliable_consonants
            timing_rng, target_rng, head_rng, noise_rng, gap_rng, skin_rng, wobble_rng = _utterance_streams(
                seed, utterance
            )
            values = _articulator_trajectories(
                vowel, consonant, rate_hz, timing_rng, target_rng, profile.articulator_range
            )
            n_frames = len(values)
            pose = _head_pose(n_frames, rate_hz, head_rng)
            face = articulate(values)  # (n_frames, 30, 3)
            if profile.skin is not None:
                face += _skin_displacement(n_frames, rate_hz, profile.skin, skin_rng)
            if profile.wobble_mm > 0:
                face += _wobble(n_frames, rate_hz, profile.wobble_mm, profile.wobble_smoothing_s, wobble_rng)
            rotation = Rotation.from_euler("xyz", pose[:, :3], degrees=True).as_matrix()
            lab = np.einsum("fij,fmj->fmi", rotation, face) + (origin + pose[:, 3:])[:, None, :]
            lab += noise_rng.normal(0.0, 1.0, size=lab.shape) * noise_mm
            lab[_gap_mask(n_frames, reliable, gap_rng)] = np.nan
            recordings[utterance] = Recording(
                coords=lab,
                markers=list(MARKERS),
                rate_hz=rate_hz,
                source=f"gnome.synth seed={seed} {utterance}"
                if speaker == "easy"
                else f"gnome.synth speaker={speaker} seed={seed} {utterance}",
            )
            table = pd.DataFrame(np.column_stack([values, pose]), columns=[*ARTICULATORS, *HEAD_POSE_COLUMNS])
            table.insert(0, "frame", np.arange(n_frames))
            table.insert(0, "utterance", utterance)
            tables.append(table)
            if reliable:
                reliable_ids.append(utterance)
    truth = pd.concat(tables, ignore_index=True)
    return Corpus(recordings=recordings, truth=truth, reliable=tuple(reliable_ids))


def write_corpus(
    corpus: Corpus, recordings_dir: str | os.PathLike, truth_path: str | os.PathLike
) -> list[Path]:
    """Write a corpus: one C3D per utterance and the truth table as CSV.

    Parameters
    ----------
    corpus : Corpus
    recordings_dir : str or path-like
        Directory for ``f"{utterance}.c3d"`` (created if missing; other files in it
        are left alone).
    truth_path : str or path-like
        CSV of :attr:`Corpus.truth`, floats as ``"%.6f"``, ``\\n`` line ends (its
        directory is created if missing).

    Returns
    -------
    list of Path
        The C3D files written, in corpus order.

    Every file is written to a temporary name and renamed into place; the same corpus
    gives the same bytes.
    """
    if not isinstance(corpus, Corpus):
        raise TypeError(f"write_corpus: corpus must be a Corpus, got {type(corpus).__name__}")
    recordings_dir = Path(recordings_dir)
    truth_path = Path(truth_path)
    recordings_dir.mkdir(parents=True, exist_ok=True)
    truth_path.parent.mkdir(parents=True, exist_ok=True)
    paths = []
    for utterance, recording in corpus.recordings.items():
        path = recordings_dir / f"{utterance}.c3d"
        write_c3d(path, recording)
        paths.append(path)
    text = corpus.truth.to_csv(index=False, float_format="%.6f", lineterminator="\n")
    write_text(text, truth_path)
    return paths
