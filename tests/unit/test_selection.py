"""A guide marker that cleaning's selection dropped is named as such, with the reason and the remedy."""

import pandas as pd
import pytest
from gnome.selection import dropped_markers, require_kept

SELECTION = pd.DataFrame(
    [
        {"kind": "marker", "name": "TT", "kept": True, "reason": ""},
        {"kind": "marker", "name": "TB", "kept": False,
         "reason": "incomplete in 1 of 2 utterances; keeping it would leave 500 marker-frames complete instead of 900"},
        {"kind": "marker", "name": "CH08", "kept": False, "reason": "dropped by configuration (drop_markers)"},
        {"kind": "marker", "name": "0021", "kept": False, "reason": "incomplete in 2 of 2 utterances"},
        {"kind": "utterance", "name": "TD", "kept": False, "reason": "unfilled gaps in TT"},
    ]
)
GUIDES = [
    {"name": "tongue tip", "markers": ["TT"]},
    {"name": "tongue body", "markers": ["TB", "TD"]},
]


def test_dropped_markers_lists_only_markers_with_their_reasons():
    assert dropped_markers(SELECTION) == {
        "TB": "incomplete in 1 of 2 utterances; keeping it would leave 500 marker-frames complete instead of 900",
        "CH08": "dropped by configuration (drop_markers)",
        "0021": "incomplete in 2 of 2 utterances",
    }


def test_a_guide_marker_dropped_by_selection_is_named_with_its_reason_and_the_keep_markers_remedy():
    message = (
        r"guide set 'tongue-and-lips', component 'tongue body': marker 'TB' is in the recordings but was dropped "
        r"by cleaning's selection \(results/clean/selection.csv: incomplete in 1 of 2 utterances; keeping it would "
        r"leave 500 marker-frames complete instead of 900\); to keep it, set cleaning.keep_markers: \[TB\]"
    )
    with pytest.raises(ValueError, match=message):
        require_kept(GUIDES, SELECTION, context="guide set 'tongue-and-lips'")


def test_every_dropped_marker_is_named_and_one_remedy_lists_them():
    guides = [*GUIDES, {"name": "odd", "markers": ["0021", "TB"]}, {"name": "failing", "markers": ["CH08"]}]
    with pytest.raises(ValueError) as raised:
        require_kept(guides, SELECTION, context="guide set 'g'")
    text = str(raised.value)
    assert text.count("was dropped by cleaning's selection") == 4
    assert "component 'odd': marker '0021'" in text
    assert "set cleaning.keep_markers: [TB, 0021]" in text
    assert "to use CH08, take it out of cleaning.drop_markers" in text


def test_kept_markers_plain_models_unused_components_and_unknown_markers_pass():
    require_kept(None, SELECTION)
    require_kept(GUIDES, SELECTION, n_components=1)  # tongue body is not among the components used
    require_kept([{"name": "jaw", "markers": ["JAW"]}], SELECTION)  # not in the table: left to the data lookup
    candidates = {"tip": {"markers": ["TT"], "axes": "z"}, "body": ["TB"]}
    with pytest.raises(ValueError, match=r"config guide_candidates, candidate 'body': marker 'TB' is in the rec"):
        require_kept(candidates, SELECTION, context="config guide_candidates")


def test_a_table_that_is_not_a_selection_is_refused():
    with pytest.raises(ValueError, match=r"selection table lacks the columns \['kept', 'reason'\]"):
        require_kept(GUIDES, SELECTION[["kind", "name"]])
