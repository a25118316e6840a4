"""Inputs shared by the tests: a small made-up face, the reduced simulated corpus, and how a
test that needs a system program says it is missing."""

import os

import numpy as np
import pytest

# Eight face markers in mm (x left-right, y front-back, z up): forehead, nose, lips, mouth corners, chin.
FACE_MARKERS = ["FHL", "FHR", "NOS", "ULC", "LLC", "LCL", "LCR", "CHN"]
FACE = np.array(
    [
        [-40.0, 80.0, 90.0],
        [40.0, 80.0, 90.0],
        [0.0, 122.0, 30.0],
        [0.0, 108.0, 0.0],
        [0.0, 106.0, -16.0],
        [25.0, 95.0, -8.0],
        [-25.0, 95.0, -8.0],
        [0.0, 100.0, -50.0],
    ]
)

# The workflow tests' reduced simulated corpus: 8 reliable VCVs and 2 that cleaning must drop.
REDUCED_CORPUS = {
    "vowels": ["a", "i"],
    "consonants": ["d", "p", "l", "sh", "t"],
    "reliable_vowels": ["a", "i"],
    "reliable_consonants": ["d", "p", "l", "sh"],
}


def unavailable(reason):
    """Skip with the reason; under CI (CI=true) what the test needs must be there, so fail instead."""
    if os.environ.get("CI") == "true":
        pytest.fail(f"{reason} (CI=true, so this is a failure, not a skip)")
    pytest.skip(reason)
