import os
import sys
from pathlib import Path

import pandas as pd
import pytest
import yaml
from hypothesis import settings

# The oracle module lives beside the tests.
sys.path.insert(0, str(Path(__file__).parent))

from hypothesis_profiles import DEFAULT_PROFILE, register  # noqa: E402

# Quick by default; .ci/run selects the full counts. --hypothesis-profile, read later by
# hypothesis' pytest plugin, overrides this.
register()
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", DEFAULT_PROFILE))

REPO = Path(__file__).resolve().parents[1]
CONFIG = yaml.safe_load((REPO / "config.yaml").read_text())


@pytest.fixture(scope="session")
def simulated_study(tmp_path_factory):
    """The full simulated speaker as the study's rules read, clean and align it (config.yaml's settings)."""
    from gnome.align import align_heads
    from gnome.clean import clean_session
    from gnome.io import read_c3d
    from gnome.synth import simulate_corpus, write_corpus

    folder = tmp_path_factory.mktemp("corpus")
    corpus = simulate_corpus(**CONFIG["simulation"])
    paths = write_corpus(corpus, folder / "recordings", folder / "truth.csv")
    recordings = {path.stem: read_c3d(path) for path in paths}
    reference = CONFIG["alignment"]["reference_markers"]
    session = clean_session(recordings, max_gap=CONFIG["cleaning"]["max_gap_frames"], keep_markers=reference)
    aligned, fit, _ = align_heads(session.coords, session.markers, reference, reference="mean")
    return {
        "session": session,
        "aligned": aligned,
        "residual": fit.residual,
        "truth": pd.read_csv(folder / "truth.csv"),
        "reference": reference,
    }
