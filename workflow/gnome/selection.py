"""Markers that config names but cleaning's selection dropped: found, and said so with the remedy.

Cleaning keeps the markers and utterances in which every kept marker is complete
(:func:`gnome.clean.select_complete`) and writes what it kept and why it dropped
the rest to ``results/clean/selection.csv`` (columns kind, name, kept, reason).
A guide marker can thus be in every recording and still be missing from the
frames the models are fitted on; :func:`require_kept` says so before any fit,
where the plain lookup of a marker could only say that it is not in the data.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

SELECTION_FILE = "results/clean/selection.csv"
SELECTION_COLUMNS = ("kind", "name", "kept", "reason")


def dropped_markers(selection):
    """The markers cleaning dropped, as a dict name -> reason, in the table's order.

    selection : DataFrame with the columns of ``selection.csv`` (kind, name,
        kept, reason), names read as text (:func:`gnome.files.read_table`).
    """
    missing = [column for column in SELECTION_COLUMNS if column not in selection.columns]
    if missing:
        raise ValueError(f"selection table lacks the columns {missing} (it has: {', '.join(map(str, selection.columns))})")
    kept = selection["kept"].astype(str).str.strip().str.lower() == "true"
    rows = selection[(selection["kind"].astype(str) == "marker") & ~kept]
    reasons = rows["reason"].fillna("").astype(str)
    return dict(zip(rows["name"].astype(str), reasons))


def _groups(guides):
    """(component name, marker names) of a guide set (list of components) or a candidate pool (mapping)."""
    if guides is None:
        return []
    if isinstance(guides, Mapping):
        items = guides.items()
    elif isinstance(guides, Sequence) and not isinstance(guides, str):
        items = [(component.get("name", "?") if isinstance(component, Mapping) else "?", component)
                 for component in guides]
    else:
        raise ValueError(f"guides must be a guide set (a list of components) or a dict of candidates, got {guides!r}")
    groups = []
    for name, spec in items:
        markers = spec.get("markers") if isinstance(spec, Mapping) else spec
        if isinstance(markers, Sequence) and not isinstance(markers, str):
            groups.append((str(name), [str(marker) for marker in markers]))
    return groups


def require_kept(guides, selection, *, n_components=None, context="guide set", source=SELECTION_FILE):
    """Refuse guides that name a marker cleaning's selection dropped, naming it, the reason and the remedy.

    Parameters
    ----------
    guides : a guide set (list of ``{name, markers, axes}``), a dict of
        candidate guides (name -> ``{markers, axes}`` or a list of markers), or
        None (a plain model: nothing to check)
    selection : DataFrame of ``selection.csv`` (see :func:`dropped_markers`)
    n_components : int, optional: of a guide set, only the first ``n_components``
        components (those a model uses) are checked
    context : how the message names the guides, e.g. ``"guide set 'paper'"``
    source : the selection file, as the message names it

    Markers the table does not list at all are left to the lookup of the
    markers in the data, which names the markers there are.

    Raises
    ------
    ValueError
        One message for every dropped marker of every component, with the
        reason from ``selection.csv`` and the config that keeps it:
        ``cleaning.keep_markers: [MARKER, ...]``, or for a marker dropped by
        ``cleaning.drop_markers``, taking it out of that list.
    """
    dropped = dropped_markers(selection)
    if n_components is not None and isinstance(guides, Sequence) and not isinstance(guides, str):
        guides = list(guides)[:n_components]
    problems, keep, by_config = [], [], []
    item = "candidate" if isinstance(guides, Mapping) else "component"
    for component, markers in _groups(guides):
        for marker in markers:
            if marker not in dropped:
                continue
            problems.append(
                f"{context}, {item} {component!r}: marker {marker!r} is in the recordings but was dropped by "
                f"cleaning's selection ({source}: {dropped[marker] or 'no reason given'})"
            )
            target = by_config if "drop_markers" in dropped[marker] else keep
            if marker not in target:
                target.append(marker)
    if not problems:
        return
    remedies = []
    if keep:
        remedies.append(
            f"to keep {'it' if len(keep) == 1 else 'them'}, set cleaning.keep_markers: [{', '.join(keep)}] "
            "(the utterances in which a kept marker has unfilled gaps are then dropped instead)"
        )
    if by_config:
        remedies.append(f"to use {', '.join(by_config)}, take {'it' if len(by_config) == 1 else 'them'} out of "
                        "cleaning.drop_markers")
    raise ValueError("; ".join(problems) + "; " + "; ".join(remedies))
