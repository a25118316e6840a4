"""The simulated speaker measured against the shape the paper publishes of its data.

The paper publishes one property of its recordings that does not depend on the guided
models: plain PCA's share of the then remaining variance per component (its Figure 6:
"nearly 60 %" for each of the first two components, "about 34 %" for the third, "about
25 %" for the others). :func:`study_relative_variance` computes that share on a simulated
speaker the way the study does: simulate (:func:`gnome.synth.simulate_corpus`), clean
(:func:`gnome.clean.clean_session`), remove head motion (:func:`gnome.alignment.align_frames`),
fit plain linear PCA (:func:`gnome.specs.fit_study_model`), each with the settings of a
config. The recordings stay in memory; the workflow's C3D files hold the same coordinates
to four decimals (mm), which changes the shares by far less than their last printed digit.

Run ``python -m gnome.calibration --speaker calibrated`` in the project folder for the table
of targets and reached values with the study's settings (``config.yaml``; ``--config FILE``
for another config).
"""

from __future__ import annotations

import argparse
from collections.abc import Mapping

import numpy as np
import pandas as pd
import yaml

from .alignment import align_frames
from .claim_numbers import PAPER_RELATIVE_VARIANCE as PAPER_SHARES
from .clean import clean_session
from .config import cleaning_arguments, load_config
from .specs import fit_study_model
from .synth import SPEAKERS, simulate_corpus

__all__ = ["PAPER_RELATIVE_VARIANCE", "TOLERANCE", "calibration_table", "main", "study_relative_variance"]

#: Plain PCA's share of the remaining variance per component in the paper (Figure 6), 0..1.
PAPER_RELATIVE_VARIANCE: tuple[float, ...] = tuple(PAPER_SHARES.values())

#: How far a reached share may lie from its target (a fraction: 0.05 is 5 percentage points).
TOLERANCE = 0.05

_ALIGNMENT_KEYS = (
    "method",
    "reference_markers",
    "weights",
    "reference",
    "reference_utterance",
    "reference_frame",
    "residual_threshold_mm",
    "warn_ratio",
)


def _study_config(config, speaker):
    if not isinstance(config, Mapping):
        raise TypeError(f"config must be a mapping as read from YAML, got {type(config).__name__}")
    raw = dict(config)
    simulation = dict(raw.get("simulation") or {})
    if speaker is not None:
        if speaker not in SPEAKERS:
            raise ValueError(f"speaker must be one of {', '.join(sorted(SPEAKERS))}, got {speaker!r}")
        simulation["speaker"] = speaker
    raw["simulation"] = simulation
    raw["corpus"] = {**(raw.get("corpus") or {}), "simulate": True}
    return load_config(raw, check_files=False)


def study_relative_variance(config, *, speaker=None):
    """Plain linear PCA's share of the remaining variance per component on a simulated speaker.

    Parameters
    ----------
    config : mapping
        A config as read from YAML (the study's: ``config.yaml``), checked and completed by
        :func:`gnome.config.load_config`. Its ``simulation``, ``cleaning``, ``alignment`` and
        ``n_components`` are used; ``corpus.simulate`` is taken as true.
    speaker : str, optional
        A key of :data:`gnome.synth.SPEAKERS`, overriding ``simulation.speaker``.

    Returns
    -------
    shares : ndarray, shape (n_components,)
        ``(|R_(k-1)|^2 - |R_k|^2) / |R_(k-1)|^2`` with ``R_k`` the residual after ``k``
        components (``R_0`` the centred data), as the study's ``relative_variance``.
    """
    settings = _study_config(config, speaker)
    corpus = simulate_corpus(**settings["simulation"])
    session = clean_session(corpus.recordings, **cleaning_arguments(settings))
    alignment = settings["alignment"]
    aligned = align_frames(
        session.coords,
        session.markers,
        session.utterance,
        session.frame,
        **{key: alignment[key] for key in _ALIGNMENT_KEYS},
    )["aligned"]
    model, _ = fit_study_model(aligned, session.markers, degree=1, n_components=settings["n_components"])
    explained = np.asarray(model.variance_explained_, dtype=np.float64)
    before = np.concatenate([[0.0], explained[:-1]])
    return (explained - before) / (1.0 - before)


def calibration_table(config, *, speaker=None):
    """Targets (:data:`PAPER_RELATIVE_VARIANCE`) beside the reached shares, per component.

    Returns a DataFrame with columns ``component`` (1..6), ``target``, ``reached`` and
    ``difference`` (reached - target), all fractions, and ``within`` (``|difference| <=``
    :data:`TOLERANCE`). Components beyond six, if the config fits more, are left out; fewer
    than six components is refused.
    """
    shares = study_relative_variance(config, speaker=speaker)
    n = len(PAPER_RELATIVE_VARIANCE)
    if len(shares) < n:
        raise ValueError(f"n_components: the calibration needs at least {n} components, the config fits {len(shares)}")
    table = pd.DataFrame(
        {
            "component": np.arange(1, n + 1),
            "target": PAPER_RELATIVE_VARIANCE,
            "reached": shares[:n],
        }
    )
    table["difference"] = table["reached"] - table["target"]
    table["within"] = table["difference"].abs() <= TOLERANCE + 1e-12
    return table


def _markdown(table):
    lines = ["| component | target (%) | reached (%) | difference (points) |", "|---:|---:|---:|---:|"]
    for row in table.itertuples():
        lines.append(
            f"| {row.component} | {100 * row.target:.0f} | {100 * row.reached:.1f} | {100 * row.difference:+.1f} |"
        )
    return "\n".join(lines)


def main(argv=None):
    """Print the calibration table as Markdown; exit status 1 when a share misses its target."""
    parser = argparse.ArgumentParser(prog="python -m gnome.calibration", description=main.__doc__)
    parser.add_argument("--config", default="config.yaml", help="the config YAML file (default: config.yaml)")
    parser.add_argument("--speaker", choices=sorted(SPEAKERS), help="the simulated speaker (default: the config's)")
    arguments = parser.parse_args(argv)
    with open(arguments.config, encoding="utf-8") as handle:
        config = yaml.safe_load(handle)
    table = calibration_table(config, speaker=arguments.speaker)
    print(_markdown(table))
    return 0 if table["within"].all() else 1


if __name__ == "__main__":
    raise SystemExit(main())
