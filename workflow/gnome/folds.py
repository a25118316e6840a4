"""Folds of whole utterances for held-out evaluation, as the validation section of config asks for them.

Frames of one utterance are strongly autocorrelated (at 100 Hz a frame and the
next are almost the same face), so frames are never split at random: every
split is by whole utterances (:func:`utterance_folds`).  :func:`plan_folds`
chooses the folds a session allows, or says why there can be none.

Reference: D. R. Roberts et al., "Cross-validation strategies for data with
temporal, spatial, hierarchical, or phylogenetic structure", Ecography 40
(2017) 913-929.  Imports nothing else of the package.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import NamedTuple

import numpy as np


#: Schemes of :func:`utterance_folds`.
FOLD_SCHEMES = ("leave-one-utterance-out", "k-fold", "leave-one-group-out")


#: The first words of a note when held-out evaluation or the bootstrap cannot be made on a session.
NOT_POSSIBLE = "not possible"


class Fold(NamedTuple):
    """One split of a session: fit on ``train``, evaluate on ``test`` (utterance names)."""

    name: str
    train: tuple[str, ...]
    test: tuple[str, ...]


def utterance_sizes(utterances, name="utterances"):
    """Distinct names in order of first appearance, and how often each occurs."""
    if isinstance(utterances, str):
        raise ValueError(f"{name} must be a sequence of utterance names, got the single string {utterances!r}")
    values = np.asarray(utterances)
    if values.ndim != 1 or values.size == 0:
        raise ValueError(f"{name} must be a non-empty 1-D sequence of utterance names, got shape {values.shape}")
    values = values.astype(str)
    names, first, counts = np.unique(values, return_index=True, return_counts=True)
    order = np.argsort(first, kind="stable")
    return [str(n) for n in names[order]], counts[order]


def vowel_groups(utterances):
    """The vowel context of each utterance named ``"vowel-consonant-vowel"`` (``"a-sh-a"`` -> ``"a"``).

    utterances : sequence of str, the utterance names (repeats allowed, e.g. one per frame)

    Returns a dict utterance -> vowel (the field before the first ``"-"``), in
    order of first appearance; for :func:`utterance_folds` with
    ``scheme="leave-one-group-out"``.  A name that is not three non-empty fields
    joined by ``"-"`` is refused: give such a session an explicit ``groups``
    mapping instead.
    """
    names, _ = utterance_sizes(utterances)
    groups = {}
    for name in names:
        fields = name.split("-")
        if len(fields) != 3 or not all(fields):
            raise ValueError(
                f"utterances: {name!r} is not named vowel-consonant-vowel (like 'a-sh-a'), so its vowel "
                "context is unknown; pass utterance_folds an explicit groups mapping instead"
            )
        groups[name] = fields[0]
    return groups


def check_integer(name, value, low, high=None):
    if (
        isinstance(value, bool)
        or not isinstance(value, (int, np.integer))
        or value < low
        or (high is not None and value > high)
    ):
        span = f"from {low} to {high}" if high is not None else f"of at least {low}"
        raise ValueError(f"{name} must be an integer {span}, got {value!r}")
    return int(value)


def check_seed(seed):
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    return int(seed)


def utterance_folds(utterances, *, scheme, k=None, seed=0, groups=None):
    """Splits of a session into training and test utterances; no utterance is ever split.

    Parameters
    ----------
    utterances : sequence of str
        The utterance of every frame, shape (n_frames,), or each utterance name
        once.  A name occurring n times counts as n frames, so with per-frame
        names the K folds are balanced in frames, with names given once in
        utterances.
    scheme : {"leave-one-utterance-out", "k-fold", "leave-one-group-out"}
        ``"leave-one-utterance-out"``: one fold per utterance, named by it;
        ``"k-fold"``: ``k`` folds ``"fold-1"``... of whole utterances.  The
        utterances are shuffled with ``seed`` and each in turn goes to the fold
        with the fewest frames so far, so the folds differ in frames by at most
        about one utterance and every fold has one utterance or more;
        ``"leave-one-group-out"``: one fold per group of ``groups`` (named by
        the group), trained on the other groups, e.g. trained on the a: and i:
        contexts and tested on u: with ``groups=vowel_groups(utterances)``.
    k : int, the number of folds of ``"k-fold"``, 2 to the number of utterances
    seed : int, the seed of the shuffle of ``"k-fold"``; the same inputs give the same folds
    groups : mapping utterance -> group, for ``"leave-one-group-out"`` only; it
        must give a group for every utterance and at least two groups.

    Returns
    -------
    list of Fold
        ``(name, train, test)``: tuples of utterance names, each in order of
        first appearance in ``utterances``.  With each scheme every utterance
        is in exactly one test set, and train and test never share one.
    """
    if scheme not in FOLD_SCHEMES:
        raise ValueError(f"scheme must be one of {list(FOLD_SCHEMES)}, got {scheme!r}")
    if k is not None and scheme != "k-fold":
        raise ValueError(f"k is only for scheme 'k-fold', got k={k!r} with scheme {scheme!r}")
    if groups is not None and scheme != "leave-one-group-out":
        raise ValueError(f"groups are only for scheme 'leave-one-group-out', got them with scheme {scheme!r}")
    seed = check_seed(seed)
    names, sizes = utterance_sizes(utterances)
    if len(names) < 2:
        raise ValueError(f"utterances: folds need at least 2 distinct utterances, got {names}")

    if scheme == "leave-one-utterance-out":
        tests = {name: [name] for name in names}
    elif scheme == "k-fold":
        if k is None:
            raise ValueError("k: scheme 'k-fold' needs the number of folds k")
        if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or not 2 <= k <= len(names):
            raise ValueError(f"k must be an integer from 2 to the number of utterances ({len(names)}), got {k!r}")
        k = int(k)
        order = np.random.default_rng(seed).permutation(len(names))
        load = np.zeros(k, dtype=np.int64)
        fold_of = np.empty(len(names), dtype=np.intp)
        for index in order:
            fold = int(np.argmin(load))  # the first of the lightest folds
            fold_of[index] = fold
            load[fold] += sizes[index]
        tests = {f"fold-{f + 1}": [n for n, g in zip(names, fold_of) if g == f] for f in range(k)}
    else:
        if groups is None:
            raise ValueError("groups: scheme 'leave-one-group-out' needs a mapping utterance -> group")
        if not isinstance(groups, Mapping):
            raise ValueError(f"groups must be a mapping utterance -> group, got {type(groups).__name__}")
        lacking = [name for name in names if name not in groups]
        if lacking:
            raise ValueError(f"groups: give no group for the utterances {lacking}")
        tests = {}
        for name in names:
            tests.setdefault(str(groups[name]), []).append(name)
        if len(tests) < 2:
            raise ValueError(
                f"groups: all {len(names)} utterances are in one group ({next(iter(tests))!r}); "
                "leave-one-group-out needs at least 2 groups"
            )
        distinct = {groups[name] for name in names}
        if len(distinct) != len(tests):
            raise ValueError(f"groups: different groups have the same name as text: {sorted(map(repr, distinct))}")
    folds = []
    for fold_name, test in tests.items():
        held_out = set(test)
        folds.append(Fold(fold_name, tuple(n for n in names if n not in held_out), tuple(test)))
    return folds


#: The schemes of the ``validation`` section of config (:func:`plan_folds`).
CONFIG_SCHEMES = ("k-fold", "leave-one-utterance-out", "leave-one-vowel-out")


class FoldPlan(NamedTuple):
    """The folds of a session for held-out evaluation, and a line saying what was decided.

    ``folds`` is empty when held-out evaluation is not possible; ``note`` then
    starts with :data:`NOT_POSSIBLE` and gives the reason.
    """

    scheme: str
    folds: tuple[Fold, ...]
    note: str

    @property
    def possible(self):
        return bool(self.folds)


def check_scheme_names(utterances, scheme):
    """Refuse a scheme that the utterance names cannot support, before any work.

    Only ``"leave-one-vowel-out"`` asks something of the names: each must be
    vowel-consonant-vowel (``"a-sh-a"``), so that its vowel context is known.
    utterances : the utterance names (repeats allowed); scheme : as in :func:`plan_folds`
    """
    if scheme not in CONFIG_SCHEMES:
        raise ValueError(f"config validation.scheme: {scheme!r} is not one of {', '.join(CONFIG_SCHEMES)}")
    if scheme != "leave-one-vowel-out":
        return
    names, _ = utterance_sizes(utterances)
    for name in names:
        fields = name.split("-")
        if len(fields) != 3 or not all(fields):
            raise ValueError(
                f"config validation.scheme: leave-one-vowel-out needs utterances named vowel-consonant-vowel "
                f"(like 'a-sh-a'), and utterance {name!r} is not; choose validation.scheme k-fold or "
                "leave-one-utterance-out"
            )


def plan_folds(utterance, *, scheme, k=5, seed=0):
    """The folds a session allows, as the ``validation`` section of config asks for them.

    Parameters
    ----------
    utterance : sequence of str, the utterance of every frame (or each name once)
    scheme : {"k-fold", "leave-one-utterance-out", "leave-one-vowel-out"}
        ``"k-fold"``: ``min(k, n)`` folds of whole utterances for a session of n
        utterances (k larger than n is no error: each utterance is then a fold
        of its own); ``"leave-one-utterance-out"``: n folds;
        ``"leave-one-vowel-out"``: one fold per vowel context of utterances named
        vowel-consonant-vowel (:func:`vowel_groups`), trained on the others.
    k : int, 2 or more (config ``validation.k``); seed : the seed of the k-fold shuffle

    Returns
    -------
    FoldPlan
        With a session of one utterance, or with leave-one-vowel-out when
        every utterance has the same vowel context, no folds and a note that
        starts with ``"not possible: "`` and says why; otherwise the folds of
        :func:`utterance_folds` and a note such as ``"k-fold: 3 folds of whole
        utterances (validation.k is 5, but the session has 3 utterances)"``.

    Raises
    ------
    ValueError
        On an unknown scheme, a k below 2, or leave-one-vowel-out with an
        utterance name that is not vowel-consonant-vowel (:func:`check_scheme_names`).
    """
    check_scheme_names(utterance, scheme)
    k = check_integer("config validation.k", k, 2)
    names, _ = utterance_sizes(utterance)
    n = len(names)
    if n < 2:
        return FoldPlan(
            scheme,
            (),
            f"{NOT_POSSIBLE}: the session has one utterance ({names[0]!r}) after cleaning, "
            "and held-out evaluation needs 2 or more",
        )
    if scheme == "k-fold":
        used = min(k, n)
        folds = utterance_folds(utterance, scheme="k-fold", k=used, seed=seed)
        if used < k:
            note = (
                f"k-fold: {used} folds of one utterance each (validation.k is {k}, "
                f"but the session has {n} utterances after cleaning)"
            )
        else:
            note = f"k-fold: {used} folds of whole utterances (seed {seed})"
        return FoldPlan(scheme, tuple(folds), note)
    if scheme == "leave-one-utterance-out":
        folds = utterance_folds(utterance, scheme="leave-one-utterance-out")
        return FoldPlan(scheme, tuple(folds), f"leave-one-utterance-out: {n} folds of one utterance each")
    groups = vowel_groups(utterance)
    contexts = list(dict.fromkeys(groups.values()))
    if len(contexts) < 2:
        return FoldPlan(
            scheme,
            (),
            f"{NOT_POSSIBLE}: leave-one-vowel-out needs 2 or more vowel contexts, and all {n} utterances "
            f"of the session after cleaning are in context {contexts[0]!r}; choose validation.scheme k-fold "
            "or leave-one-utterance-out",
        )
    folds = utterance_folds(utterance, scheme="leave-one-group-out", groups=groups)
    return FoldPlan(
        scheme, tuple(folds), f"leave-one-vowel-out: {len(folds)} folds, one per vowel context ({', '.join(contexts)})"
    )


def make_folds(utterance, *, scheme="leave-one-vowel-out", k=5, seed=0):
    """Folds of whole utterances for the validation section of config.

    ``leave-one-vowel-out`` trains on two vowel contexts and tests on the third
    (utterances named vowel-consonant-vowel); ``k-fold`` and
    ``leave-one-utterance-out`` as :func:`utterance_folds`.
    """
    if scheme == "leave-one-vowel-out":
        return utterance_folds(utterance, scheme="leave-one-group-out", groups=vowel_groups(utterance))
    if scheme == "k-fold":
        return utterance_folds(utterance, scheme="k-fold", k=k, seed=seed)
    if scheme == "leave-one-utterance-out":
        return utterance_folds(utterance, scheme="leave-one-utterance-out")
    raise ValueError(f"config validation.scheme: {scheme!r} is not leave-one-vowel-out, k-fold or leave-one-utterance-out")
