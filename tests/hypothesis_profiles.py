"""Hypothesis profiles: ``quick`` by default, ``ci`` for the full counts CI runs.

A test that sets no count runs the profile's ``max_examples``; a test that needs more (or fewer)
states its count under ``ci`` through :func:`examples`, which scales it to the loaded profile.
``tests/conftest.py`` registers the profiles and loads the one ``HYPOTHESIS_PROFILE`` names;
pytest's ``--hypothesis-profile`` option, read after it, takes precedence.
"""

from __future__ import annotations

from hypothesis import settings

#: Examples per test under each profile. ``ci`` is hypothesis' own default, which every count
#: below is stated against.
MAX_EXAMPLES = {"quick": 20, "ci": 100}
DEFAULT_PROFILE = "quick"


def register() -> None:
    # No deadline: a per-example time limit is a wall-clock assertion that flakes on a shared
    # machine; speed is measured in benchmarks/. print_blob lets a CI failure be replayed.
    settings.register_profile("quick", max_examples=MAX_EXAMPLES["quick"], deadline=None)
    settings.register_profile("ci", max_examples=MAX_EXAMPLES["ci"], deadline=None, print_blob=True)


def examples(ci_count: int) -> int:
    """``ci_count`` (the test's examples under ``ci``) scaled to the loaded profile, at least 1.

    Read at decoration time, after the profile is loaded (conftest and pytest_configure run
    before test modules are imported).
    """
    return max(1, round(ci_count * settings.default.max_examples / MAX_EXAMPLES["ci"]))
