"""Which markers and utterances cleaning keeps, and the table that says so.

Cleaning keeps the markers and utterances in which every kept marker is complete: the
choice is the marker set that keeps the most data, found by branch and bound
(:func:`select_complete`, returning a :class:`Selection`).  What was kept, and why the rest
was dropped, is written to ``results/clean/selection.csv`` (columns kind, name, kept,
reason; :meth:`Selection.table`).  A guide marker can thus be in every recording and still
be missing from the frames the models are fitted on; the later stages read the table back
and :func:`require_kept` says so before any fit, where the plain lookup of a marker could
only say that it is not in the data.  The choice and the reading of its table share this
module, so the table's columns are stated once.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

#: Where the cleaning rule writes the table, and its columns.
SELECTION_FILE = "results/clean/selection.csv"
SELECTION_COLUMNS = ("kind", "name", "kept", "reason")

#: Methods of :func:`select_complete`.
SELECTION_METHODS = ("auto", "exact", "greedy")

#: Default node budget of the exact selection (``method="auto"``).
DEFAULT_NODE_BUDGET = 200_000


@dataclass
class Selection:
    """The markers and utterances kept, the reasons for what was dropped, and how they were chosen.

    markers, utterances : kept, in the order given
    dropped_markers, dropped_utterances : name -> reason
    data_kept : kept markers x frames of the kept utterances
    method : ``"branch-and-bound"`` (exact search, completed), ``"branch-and-bound
        (node budget reached)"`` (stopped early: the best set found, at least as
        good as the greedy's) or ``"greedy"``
    optimal : whether ``data_kept`` is proven to be the most data any allowed choice keeps
    upper_bound : a proven upper bound of the data any allowed choice keeps
        (equal to ``data_kept`` when optimal)
    nodes : nodes of the exact search visited (0 for the greedy)
    """

    markers: list[str]
    utterances: list[str]
    dropped_markers: dict[str, str] = field(default_factory=dict)
    dropped_utterances: dict[str, str] = field(default_factory=dict)
    data_kept: int = 0
    method: str = "greedy"
    optimal: bool = False
    upper_bound: int = 0
    nodes: int = 0

    def table(self, markers, utterances):
        """One row per marker and utterance: kind, name, kept, reason (empty when kept)."""
        rows = [
            {"kind": "marker", "name": m, "kept": m in self.markers, "reason": self.dropped_markers.get(m, "")}
            for m in markers
        ]
        rows += [
            {"kind": "utterance", "name": u, "kept": u in self.utterances, "reason": self.dropped_utterances.get(u, "")}
            for u in utterances
        ]
        return pd.DataFrame(rows, columns=list(SELECTION_COLUMNS))


def _data_for(complete, frames, mask):
    rows = complete[:, mask].all(axis=1)
    return int(mask.sum()) * int(frames[rows].sum())


def _greedy(complete, frames, allowed, forced):
    """Greedy backward elimination from ``allowed``; returns (mask, data, [(data, dropped index)] steps)."""
    active = allowed.copy()
    steps = [(active.copy(), _data_for(complete, frames, active), None)]
    while True:
        candidates = np.flatnonzero(active & ~forced)
        if candidates.size == 0 or active.sum() <= 1:
            break
        best = None
        for m in candidates:
            trial = active.copy()
            trial[m] = False
            key = (_data_for(complete, frames, trial), -int(complete[:, m].sum()), m)
            if best is None or key > best[0]:
                best = (key, m)
        active[best[1]] = False
        steps.append((active.copy(), best[0][0], int(best[1])))
    best_index = max(range(len(steps)), key=lambda i: (steps[i][1], int(steps[i][0].sum())))
    mask, data, _ = steps[best_index]
    return mask, data, [(step_data, dropped) for _, step_data, dropped in steps[1 : best_index + 1]]


def _bound(n_in, rows_frames, sub, f):
    """Upper bound of the data of any completion, with at least one more marker, of a search node.

    ``n_in`` markers are in; ``sub`` (available rows x undecided markers) says
    which undecided markers are complete in each row, and ``f`` the frames each
    undecided marker keeps.  Marker side: adding s markers keeps at most the
    s-th largest f frames.  Row side: a row can be kept with c markers only if
    n_in plus its complete undecided markers reach c.
    """
    if f.size == 0:
        return 0
    sizes = n_in + np.arange(1, f.size + 1)
    marker_bound = int(np.max(sizes * np.sort(f)[::-1]))
    extra = sub.sum(axis=1)
    exactly = np.bincount(extra, weights=rows_frames, minlength=f.size + 1)
    at_least = np.cumsum(exactly[::-1])[::-1]
    row_bound = int(np.max(sizes * at_least[1:]))
    return min(marker_bound, row_bound)


def _root_bound(complete, frames, allowed, forced):
    """Upper bound of the data of every allowed marker set (the bound of the search's root)."""
    rows = complete[:, forced].all(axis=1)
    undecided = np.flatnonzero(allowed & ~forced)
    sub = complete[rows][:, undecided]
    forced_data = int(forced.sum()) * int(frames[rows].sum())
    return max(forced_data, _bound(int(forced.sum()), frames[rows], sub, frames[rows] @ sub))


class _BudgetReached(Exception):
    pass


def _branch_and_bound(complete, frames, allowed, forced, incumbent_mask, incumbent_data, node_budget):
    """Exact search over marker subsets from an incumbent; returns (mask, data, completed, nodes)."""
    best = {"mask": incumbent_mask.copy(), "data": incumbent_data}
    nodes = 0

    def visit(included, rows, undecided):
        nonlocal nodes
        nodes += 1
        if node_budget is not None and nodes > node_budget:
            raise _BudgetReached
        rows_frames = frames[rows]
        available = int(rows_frames.sum())
        if available == 0:
            return
        sub = complete[rows][:, undecided]
        f = rows_frames @ sub
        # A marker complete in every available row costs nothing: always take it.
        free = f == available
        if free.any():
            included = included.copy()
            included[undecided[free]] = True
            undecided, sub, f = undecided[~free], sub[:, ~free], f[~free]
        n_in = int(included.sum())
        data = n_in * available
        if data > best["data"]:
            best["mask"], best["data"] = included.copy(), data
        if undecided.size == 0 or _bound(n_in, rows_frames, sub, f) <= best["data"]:
            return
        # Branch on the undecided marker that keeps the most frames: in first, then out.
        pick = int(np.argmax(f))
        marker = undecided[pick]
        rest = np.delete(undecided, pick)
        with_marker = included.copy()
        with_marker[marker] = True
        visit(with_marker, rows & complete[:, marker], rest)
        visit(included, rows, rest)

    try:
        visit(forced.copy(), complete[:, forced].all(axis=1), np.flatnonzero(allowed & ~forced))
        completed = True
    except _BudgetReached:
        completed = False
        nodes = node_budget
    return best["mask"], best["data"], completed, nodes


def _check_names(argument, names, known, kind):
    names = list(dict.fromkeys(names))
    unknown = [n for n in names if n not in known]
    if unknown:
        raise ValueError(f"{argument}: {kind} {unknown} are not in the recordings ({kind}s are: {', '.join(known)})")
    return names


def select_complete(
    complete,
    frames,
    markers,
    utterances,
    *,
    keep_markers=(),
    drop_markers=(),
    keep_utterances=(),
    drop_utterances=(),
    min_utterance_frames=1,
    method="auto",
    node_budget=DEFAULT_NODE_BUDGET,
):
    """Choose markers and utterances so that every kept marker is complete in every kept utterance.

    The data kept is (number of kept markers) x (frames of the kept
    utterances).  Given the markers, the kept utterances are all those in which
    every kept marker is complete, so the choice is one of markers, and the
    best choice is the marker set (holding ``keep_markers``, none of
    ``drop_markers``) that keeps the most data.  Utterances in
    ``keep_utterances`` are always kept: markers incomplete in one of them are
    not candidates.  Utterances in ``drop_utterances``, and those with fewer than
    ``min_utterance_frames`` frames, are left out first.

    Methods:

    ``"greedy"``
        Backward elimination: start from all candidate markers; drop the one
        whose removal keeps the most data (ties: the marker complete in the
        fewest utterances, then the later marker in ``markers``); repeat until
        only forced markers (or one marker) remain; return the best set seen
        (ties: the one with more markers).  Not guaranteed optimal (the problem
        is a maximum edge biclique, NP-hard); it is reported optimal only when
        it reaches the upper bound below.
    ``"exact"``
        Depth-first branch and bound over the candidate markers, started from
        the greedy's result and replacing it only by a set keeping strictly
        more data.  At each node (markers in, markers out, markers undecided)
        the rows are the utterances complete in all markers in; undecided
        markers complete in all of them are taken at once (they cost nothing),
        and the node is pruned when an upper bound of every completion does
        not exceed the best data found: the smaller of (markers in + s) x (s-th
        largest frames an undecided marker keeps), maximised over s, and
        (size c) x (frames of the rows that can hold c markers), maximised over
        c.  A completed search proves the result optimal.
    ``"auto"`` (default)
        ``"exact"`` within ``node_budget`` nodes; when the budget is reached,
        the best set found (never worse than the greedy's) is returned with
        ``optimal=False``.  On the simulated speaker (30 markers, 4 forced,
        100 utterances) the search completes in about 18 000 nodes and proves
        the greedy's choice optimal; the default budget of 200 000 nodes takes
        a few seconds.

    Guarantee: every kept marker is complete in every kept utterance (by
    construction), the kept utterances are all allowed utterances in which the
    kept markers are complete, and when ``Selection.optimal`` is True no marker
    set allowed by the configuration keeps more data.

    Parameters
    ----------
    complete : ndarray of bool, shape (n_utterances, n_markers)
        Whether each marker is present in every frame of each utterance.
    frames : ndarray of int, shape (n_utterances,), frames per utterance
    markers, utterances : sequences of names for the columns and rows
    keep_markers : markers that must be kept (the head reference markers)
    drop_markers : markers that must not be kept
    keep_utterances : utterances that must be kept
    drop_utterances : utterances that must not be kept
    min_utterance_frames : int, fewest frames an utterance must have to be kept
    method : ``"auto"``, ``"exact"`` or ``"greedy"``
    node_budget : int, nodes the ``"auto"`` search may visit

    Returns
    -------
    Selection
    """
    complete = np.asarray(complete, dtype=bool)
    frames = np.asarray(frames, dtype=np.int64)
    markers = list(markers)
    utterances = list(utterances)
    if complete.shape != (len(utterances), len(markers)):
        raise ValueError(
            f"complete must have shape (n_utterances, n_markers) = ({len(utterances)}, {len(markers)}), "
            f"got {complete.shape}"
        )
    if frames.shape != (len(utterances),):
        raise ValueError(f"frames must have shape ({len(utterances)},), one count per utterance, got {frames.shape}")
    if method not in SELECTION_METHODS:
        raise ValueError(f"method must be one of {', '.join(map(repr, SELECTION_METHODS))}, got {method!r}")
    if (
        isinstance(min_utterance_frames, bool)
        or not isinstance(min_utterance_frames, (int, np.integer))
        or min_utterance_frames < 1
    ):
        raise ValueError(f"min_utterance_frames must be a whole number of frames, 1 or more, got {min_utterance_frames!r}")
    if method == "auto" and (int(node_budget) != node_budget or node_budget < 1):
        raise ValueError(f"node_budget must be a whole number of nodes, 1 or more, got {node_budget!r}")
    unknown = [m for m in keep_markers if m not in markers]
    if unknown:
        raise ValueError(f"markers to keep {unknown} are not in the recordings (markers are: {', '.join(markers)})")
    drop_markers = _check_names("drop_markers", drop_markers, markers, "marker")
    keep_utterances = _check_names("keep_utterances", keep_utterances, utterances, "utterance")
    drop_utterances = _check_names("drop_utterances", drop_utterances, utterances, "utterance")
    both = [m for m in drop_markers if m in keep_markers]
    if both:
        raise ValueError(f"markers {both} are both to keep (keep_markers) and to drop (drop_markers)")
    both = [u for u in drop_utterances if u in keep_utterances]
    if both:
        raise ValueError(f"utterances {both} are both to keep (keep_utterances) and to drop (drop_utterances)")
    short = frames < min_utterance_frames
    too_short = [
        f"{u} ({n} frame{'s' if n != 1 else ''})" for u, n, s in zip(utterances, frames, short) if s and u in keep_utterances
    ]
    if too_short:
        raise ValueError(
            f"utterances {', '.join(too_short)} must be kept (keep_utterances) but are shorter than the "
            f"minimum of {min_utterance_frames} frames (min_utterance_frames)"
        )

    forced = np.array([m in keep_markers for m in markers], dtype=bool)
    allowed = np.array([m not in drop_markers for m in markers], dtype=bool)
    row_allowed = np.array([u not in drop_utterances for u in utterances], dtype=bool) & ~short
    dropped_markers = {m: "dropped by configuration (drop_markers)" for m in drop_markers}
    for index, name in enumerate(markers):
        blocked = [u for u, row in zip(utterances, complete) if u in keep_utterances and not row[index]]
        if not blocked:
            continue
        if forced[index]:
            raise ValueError(
                f"marker {name!r} must be kept (keep_markers) but is incomplete in utterance(s) "
                f"{', '.join(blocked)}, which must be kept too (keep_utterances)"
            )
        if allowed[index]:
            allowed[index] = False
            dropped_markers[name] = f"incomplete in {', '.join(blocked)}, which must be kept (keep_utterances)"
    # Dropped utterances are rows no marker is complete in.
    search = complete & row_allowed[:, None]

    greedy_mask, greedy_data, greedy_steps = _greedy(search, frames, allowed, forced)
    bound = _root_bound(search, frames, allowed, forced)
    if method == "greedy":
        mask, data, nodes = greedy_mask, greedy_data, 0
        optimal = data >= bound
        label = "greedy"
    else:
        budget = None if method == "exact" else int(node_budget)
        mask, data, completed, nodes = _branch_and_bound(
            search, frames, allowed, forced, greedy_mask, greedy_data, budget
        )
        optimal = completed or data >= bound
        if completed:
            bound = data
        label = "branch-and-bound" if completed else "branch-and-bound (node budget reached)"

    rows = search[:, mask].all(axis=1) & row_allowed
    if not mask.any():
        rows = row_allowed.copy()
    kept_markers = [m for m, keep in zip(markers, mask) if keep]
    kept_utterances = [u for u, keep in zip(utterances, rows) if keep]
    n_candidate_rows = int(row_allowed.sum())
    if method == "greedy":
        for step, (step_data, dropped) in enumerate(greedy_steps, start=1):
            n_incomplete = int((~search[row_allowed, dropped]).sum())
            dropped_markers.setdefault(
                markers[dropped],
                f"incomplete in {n_incomplete} of {n_candidate_rows} utterances; dropped at step {step}, "
                f"after which {step_data} marker-frames are complete",
            )
    for index in np.flatnonzero(allowed & ~mask):
        trial = mask.copy()
        trial[index] = True
        n_incomplete = int((~search[row_allowed, index]).sum())
        dropped_markers.setdefault(
            markers[index],
            f"incomplete in {n_incomplete} of {n_candidate_rows} utterances; keeping it would leave "
            f"{_data_for(search, frames, trial)} marker-frames complete instead of {data}",
        )
    dropped_utterances = {}
    for u, keep, row, permitted, n_frames in zip(utterances, rows, complete, row_allowed, frames):
        if u in drop_utterances:
            dropped_utterances[u] = "dropped by configuration (drop_utterances)"
        elif not permitted:
            dropped_utterances[u] = (
                f"{n_frames} frame{'s' if n_frames != 1 else ''}, shorter than the minimum of "
                f"{min_utterance_frames} frames (min_utterance_frames)"
            )
        elif not keep:
            gaps = [m for m, ok, kept in zip(markers, row, mask) if kept and not ok]
            dropped_utterances[u] = "unfilled gaps in " + ", ".join(gaps)
    return Selection(
        kept_markers,
        kept_utterances,
        {m: dropped_markers[m] for m in markers if m in dropped_markers},
        dropped_utterances,
        data,
        method=label,
        optimal=bool(optimal),
        upper_bound=int(max(bound, data)),
        nodes=int(nodes),
    )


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
