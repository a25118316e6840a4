"""Praat TextGrids as the segments that cut recordings into utterances (config ``corpus.segments.textgrid``).

Each recording has a TextGrid found by a pattern with the placeholders
``{stem}`` (the recording's file name without its extension) and ``{dir}``
(its folder): ``"{dir}/{stem}.TextGrid"`` beside the recording,
``"textgrids/{stem}.TextGrid"`` in a folder of their own.  The intervals of one
interval tier with a label become the segments; empty (or blank) intervals are
the gaps between them.  Times are seconds from the recording's first frame.

Files are parsed by praatio (long and short text formats); the text is decoded
here first, since Praat writes UTF-8 or, for labels beyond ASCII, UTF-16 with a
byte-order mark.
"""

from __future__ import annotations

import os
import string
from pathlib import Path

from praatio.utilities import errors as praatio_errors
from praatio.utilities import textgrid_io

from .recording import Segment

#: The placeholders a TextGrid pattern may hold.
PLACEHOLDERS = ("stem", "dir")

#: How far (in seconds) an interval may reach past the recording's end and still count as inside:
#: the rounding of times written with a few digits.
TIME_TOLERANCE_S = 1e-6


class TextGridError(ValueError):
    """A TextGrid that cannot be read or does not fit its recording; the message names the file."""


def pattern_problems(pattern, key="config corpus.segments.textgrid"):
    """What is wrong with a TextGrid pattern, one line each (empty when it is usable)."""
    try:
        fields = [field for _, field, _, _ in string.Formatter().parse(pattern) if field is not None]
    except ValueError as error:
        return [f"{key}: {pattern!r} is not a pattern of the form 'textgrids/{{stem}}.TextGrid' ({error})"]
    problems = []
    unknown = [field for field in fields if field not in PLACEHOLDERS]
    if unknown:
        problems.append(
            f"{key}: {pattern!r} holds the placeholders {', '.join('{' + f + '}' for f in unknown)}; "
            "only {stem} (the recording's name without extension) and {dir} (its folder) are known"
        )
    if "stem" not in fields:
        problems.append(
            f"{key}: {pattern!r} must hold {{stem}}, for one TextGrid per recording "
            "(for example '{dir}/{stem}.TextGrid' beside each recording)"
        )
    return problems


def textgrid_path(pattern, recording):
    """The TextGrid of a recording file by the pattern (relative paths stay relative)."""
    problems = pattern_problems(pattern)
    if problems:
        raise TextGridError(problems[0])
    recording = Path(recording)
    return os.path.normpath(pattern.format(stem=recording.stem, dir=str(recording.parent)))


def _decode(path):
    """The text of a TextGrid file: UTF-16 with a byte-order mark (as Praat writes it), else UTF-8."""
    data = Path(path).read_bytes()
    if data.startswith((b"\xff\xfe", b"\xfe\xff")):
        encoding = "utf-16"
    elif data.startswith(b"\xef\xbb\xbf"):
        encoding = "utf-8-sig"
    else:
        encoding = "utf-8"
    try:
        return data.decode(encoding)
    except UnicodeDecodeError as error:
        raise TextGridError(
            f"{path}: not a TextGrid in UTF-8 or UTF-16 (with a byte-order mark), as Praat writes them ({error})"
        ) from None


def read_tiers(path):
    """The tiers of a TextGrid file, as praatio parses them (dicts with name, class, entries, xmin, xmax).

    Entries keep the empty intervals, so that interval k is the k-th interval Praat shows
    (numbered from 1).
    """
    try:
        text = _decode(path)
    except FileNotFoundError:
        raise TextGridError(f"{path}: no such TextGrid file") from None
    if "TextGrid" not in text[:200]:
        raise TextGridError(f"{path}: not a Praat TextGrid (its header does not say Object class = \"TextGrid\")")
    try:
        parsed = textgrid_io.parseTextgridStr(text, includeEmptyIntervals=True)
    except (praatio_errors.PraatioException, ValueError, IndexError, KeyError) as error:
        raise TextGridError(f"{path}: cannot be read as a TextGrid ({type(error).__name__}: {error})") from None
    return [{**tier, "entries": list(tier["entries"])} for tier in parsed["tiers"]]


def tier_names(path):
    """The names of the tiers of a TextGrid file, in file order."""
    return [str(tier["name"]) for tier in read_tiers(path)]


def textgrid_segments(path, tier, *, duration_s=None, recording=None):
    """The labelled intervals of one interval tier of a TextGrid, as segments.

    Parameters
    ----------
    path : the TextGrid file
    tier : the name of an interval tier
    duration_s : how long the recording lasts (n_frames / rate_hz); an interval
        reaching outside 0 to duration_s is refused.  None skips that check.
    recording : how messages name the recording

    Returns
    -------
    list of gnome.recording.Segment (label stripped of surrounding blanks, tier ``tier``),
    in file order; intervals with an empty or blank label are left out.

    Raises
    ------
    TextGridError
        Naming the file: unreadable, the tier missing (with the tiers it has), named
        twice, a point tier, holding no labelled interval, or an interval outside
        the recording (with its number and times).
    """
    tiers = read_tiers(path)
    names = [str(t["name"]) for t in tiers]
    chosen = [t for t in tiers if str(t["name"]) == tier]
    if not chosen:
        raise TextGridError(
            f"{path}: has no tier {tier!r} (config corpus.segments.tier); its tiers are: "
            f"{', '.join(repr(name) for name in names) or 'none'}"
        )
    if len(chosen) > 1:
        raise TextGridError(f"{path}: has {len(chosen)} tiers named {tier!r}; rename them so the tier is one")
    chosen = chosen[0]
    if chosen["class"] != "IntervalTier":
        raise TextGridError(
            f"{path}: tier {tier!r} is a point tier ({chosen['class']}); utterances need an interval tier"
        )
    where = f" of {recording}" if recording else ""
    segments = []
    for number, (start_s, end_s, label) in enumerate(chosen["entries"], start=1):
        label = str(label).strip()
        if not label:
            continue
        start_s, end_s = float(start_s), float(end_s)
        if duration_s is not None and (start_s < -TIME_TOLERANCE_S or end_s > duration_s + TIME_TOLERANCE_S):
            raise TextGridError(
                f"{path}: tier {tier!r}, interval {number} ({label!r}, {start_s:g}-{end_s:g} s) reaches outside "
                f"the recording{where} (0-{duration_s:g} s)"
            )
        segments.append(Segment(label, start_s, end_s, tier))
    if not segments:
        raise TextGridError(f"{path}: tier {tier!r} has no interval with a label")
    return segments
