"""Praat TextGrids as the segments that cut recordings into utterances (corpus.segments.textgrid)."""

import numpy as np
import pytest

from gnome.config import ConfigError, check_recordings, load_config, recordings_table, textgrid_files
from gnome.io import write_trc
from gnome.recording import Recording
from gnome.reading import read_session
from gnome.textgrid import TextGridError, pattern_problems, textgrid_path, textgrid_segments, tier_names

RATE = 100.0
N_FRAMES = 300  # 3 s

# (start, end, label) of the words tier, empty intervals between the words, as Praat keeps them.
WORDS = [
    (0.0, 0.5, ""),
    (0.5, 1.0, "ada"),
    (1.0, 1.2, ""),
    (1.2, 1.8, "idi"),
    (1.8, 2.0, "  "),
    (2.0, 2.6, "ada"),
    (2.6, 3.0, ""),
]


def long_take(path):
    rng = np.random.default_rng(0)
    coords = np.cumsum(rng.normal(scale=0.2, size=(N_FRAMES, 3, 3)), axis=0) + 100.0
    write_trc(path, Recording(coords, ["A", "B", "C"], RATE))
    return coords


def long_format(words, xmax=3.0):
    """A TextGrid in Praat's long text format, with an interval tier and a point tier."""
    lines = [
        'File type = "ooTextFile"',
        'Object class = "TextGrid"',
        "",
        "xmin = 0 ",
        f"xmax = {xmax:g} ",
        "tiers? <exists> ",
        "size = 2 ",
        "item []: ",
        "    item [1]:",
        '        class = "IntervalTier" ',
        '        name = "words" ',
        "        xmin = 0 ",
        f"        xmax = {xmax:g} ",
        f"        intervals: size = {len(words)} ",
    ]
    for number, (start, end, label) in enumerate(words, start=1):
        lines += [
            f"        intervals [{number}]:",
            f"            xmin = {start:g} ",
            f"            xmax = {end:g} ",
            f'            text = "{label}" ',
        ]
    lines += [
        "    item [2]:",
        '        class = "TextTier" ',
        '        name = "events" ',
        "        xmin = 0 ",
        f"        xmax = {xmax:g} ",
        "        points: size = 1 ",
        "        points [1]:",
        "            number = 1.5 ",
        '            mark = "click" ',
    ]
    return "\n".join(lines) + "\n"


def short_format(words, xmax=3.0):
    """The same TextGrid in Praat's short text format."""
    lines = ['File type = "ooTextFile"', 'Object class = "TextGrid"', "", "0", f"{xmax:g}", "<exists>", "2"]
    lines += ['"IntervalTier"', '"words"', "0", f"{xmax:g}", str(len(words))]
    for start, end, label in words:
        lines += [f"{start:g}", f"{end:g}", f'"{label}"']
    lines += ['"TextTier"', '"events"', "0", f"{xmax:g}", "1", "1.5", '"click"']
    return "\n".join(lines) + "\n"


def check_cut(session, coords, stem="take"):
    assert list(session) == [f"{stem}-ada_1", f"{stem}-idi", f"{stem}-ada_2"]
    # [start, end) at 100 Hz: frames 50..99, 120..179, 200..259.
    np.testing.assert_allclose(session[f"{stem}-ada_1"].coords, coords[50:100], atol=1e-4)
    np.testing.assert_allclose(session[f"{stem}-idi"].coords, coords[120:180], atol=1e-4)
    np.testing.assert_allclose(session[f"{stem}-ada_2"].coords, coords[200:260], atol=1e-4)


@pytest.mark.parametrize("writer", [long_format, short_format], ids=["long", "short"])
def test_a_take_is_cut_by_the_labelled_intervals_of_a_tier_beside_it(tmp_path, writer):
    coords = long_take(tmp_path / "take.trc")
    (tmp_path / "take.TextGrid").write_text(writer(WORDS), encoding="utf-8")
    segments = {"textgrid": "{dir}/{stem}.TextGrid", "tier": "words"}
    session = read_session([tmp_path / "take.trc"], segments=segments)
    check_cut(session, coords)
    assert tier_names(tmp_path / "take.TextGrid") == ["words", "events"]


@pytest.mark.parametrize("encoding", ["utf-16-be", "utf-16-le"])
def test_a_utf16_textgrid_as_praat_writes_it_is_read(tmp_path, encoding):
    coords = long_take(tmp_path / "take.trc")
    words = [(0.5, 1.0, "église"), (1.2, 1.8, "ʃa")]
    folder = tmp_path / "grids"
    folder.mkdir()
    # Praat writes labels beyond ASCII as UTF-16 with a byte-order mark.
    (folder / "take.TextGrid").write_bytes(("\ufeff" + long_format(words)).encode(encoding))
    session = read_session(
        [tmp_path / "take.trc"], segments={"textgrid": str(tmp_path / "grids" / "{stem}.TextGrid"), "tier": "words"}
    )
    assert list(session) == ["take-église", "take-ʃa"]
    np.testing.assert_allclose(session["take-ʃa"].coords, coords[120:180], atol=1e-4)


def test_only_the_chosen_labels_are_kept(tmp_path):
    long_take(tmp_path / "take.trc")
    (tmp_path / "take.TextGrid").write_text(short_format(WORDS), encoding="utf-8")
    session = read_session(
        [tmp_path / "take.trc"], segments={"textgrid": "{dir}/{stem}.TextGrid", "tier": "words", "labels": ["idi"]}
    )
    assert list(session) == ["take-idi"]


def test_an_interval_outside_the_recording_names_the_file_tier_and_interval(tmp_path):
    long_take(tmp_path / "take.trc")
    words = [(0.5, 1.0, "ada"), (1.0, 2.9, ""), (2.9, 3.2, "idi")]
    (tmp_path / "take.TextGrid").write_text(long_format(words, xmax=3.2), encoding="utf-8")
    with pytest.raises(
        ValueError,
        match=r"take.TextGrid: tier 'words', interval 3 \('idi', 2.9-3.2 s\) reaches outside the recording "
        r"of .*take.trc \(0-3 s\)",
    ):
        read_session([tmp_path / "take.trc"], segments={"textgrid": "{dir}/{stem}.TextGrid", "tier": "words"})


def test_a_missing_tier_names_the_tiers_the_file_has(tmp_path):
    (tmp_path / "take.TextGrid").write_text(long_format(WORDS), encoding="utf-8")
    with pytest.raises(TextGridError, match=r"take.TextGrid: has no tier 'phones' .*its tiers are: 'words', 'events'"):
        textgrid_segments(tmp_path / "take.TextGrid", "phones")
    with pytest.raises(TextGridError, match=r"tier 'events' is a point tier \(TextTier\)"):
        textgrid_segments(tmp_path / "take.TextGrid", "events")


def test_a_tier_without_labels_and_a_file_that_is_no_textgrid_are_refused(tmp_path):
    (tmp_path / "empty.TextGrid").write_text(long_format([(0.0, 3.0, "")]), encoding="utf-8")
    with pytest.raises(TextGridError, match=r"empty.TextGrid: tier 'words' has no interval with a label"):
        textgrid_segments(tmp_path / "empty.TextGrid", "words")
    (tmp_path / "notes.TextGrid").write_text("some notes\n", encoding="utf-8")
    with pytest.raises(TextGridError, match=r"notes.TextGrid: not a Praat TextGrid"):
        textgrid_segments(tmp_path / "notes.TextGrid", "words")
    (tmp_path / "latin1.TextGrid").write_bytes(long_format([(0.5, 1.0, "église")]).encode("latin-1"))
    with pytest.raises(TextGridError, match=r"latin1.TextGrid: not a TextGrid in UTF-8 or UTF-16"):
        textgrid_segments(tmp_path / "latin1.TextGrid", "words")
    with pytest.raises(TextGridError, match=r"missing.TextGrid: no such TextGrid file"):
        textgrid_segments(tmp_path / "missing.TextGrid", "words")


def test_patterns_name_a_textgrid_per_recording():
    assert textgrid_path("{dir}/{stem}.TextGrid", "data/s1/take.c3d") == "data/s1/take.TextGrid"
    assert textgrid_path("{dir}/{stem}.TextGrid", "take.c3d") == "take.TextGrid"
    assert textgrid_path("grids/{stem}.TextGrid", "data/take.pos") == "grids/take.TextGrid"
    assert pattern_problems("grids/{stem}.TextGrid") == []
    assert "only {stem}" in pattern_problems("grids/{speaker}/{stem}.TextGrid")[0]
    assert "must hold {stem}" in pattern_problems("grids/all.TextGrid")[0]
    with pytest.raises(TextGridError, match=r"holds the placeholders \{name\}"):
        textgrid_path("{name}.TextGrid", "take.c3d")


def session_config(segments, **corpus):
    return {
        "corpus": {"simulate": False, "recordings": ["take.trc", "other.trc"], "segments": segments, **corpus},
        "alignment": {"method": "none"},
    }


def test_the_config_names_the_textgrids_as_files_and_checks_they_exist_with_the_tier(tmp_path):
    long_take(tmp_path / "take.trc")
    long_take(tmp_path / "other.trc")
    (tmp_path / "take.TextGrid").write_text(long_format(WORDS), encoding="utf-8")
    segments = {"textgrid": "{dir}/{stem}.TextGrid", "tier": "words"}
    with pytest.raises(
        ConfigError,
        match=r"config corpus.segments.textgrid: pattern '\{dir\}/\{stem\}.TextGrid' names TextGrids that do not "
        r"exist \(in .*\): 'other.TextGrid' \(for other.trc\)",
    ):
        load_config(session_config(segments), base_dir=tmp_path)
    (tmp_path / "other.TextGrid").write_text(short_format([(0.0, 1.0, "x")]), encoding="utf-8")
    config = load_config(session_config(segments), base_dir=tmp_path)
    assert textgrid_files(config, ["take.trc", "other.trc"]) == ["take.TextGrid", "other.TextGrid"]
    with pytest.raises(
        ConfigError, match=r"config corpus.segments.tier: TextGrid 'take.TextGrid' has no tier 'phones'; its tiers "
        r"are: 'words', 'events'"
    ):
        load_config(session_config({**segments, "tier": "phones"}), base_dir=tmp_path)


def test_textgrid_settings_that_cannot_work_are_refused(tmp_path):
    problems = {
        "needs corpus.segments.tier": {"textgrid": "{stem}.TextGrid"},
        "names both textgrid and intervals": {"textgrid": "{stem}.TextGrid", "tier": "w", "intervals": "i.csv"},
        r"only \{stem\} .* and \{dir\} .* are known": {"textgrid": "{stem}_{speaker}.TextGrid", "tier": "w"},
    }
    for message, segments in problems.items():
        with pytest.raises(ConfigError, match=message):
            load_config(session_config(segments), check_files=False)
    with pytest.raises(ConfigError, match=r"corpus.segments.textgrid.*does not match"):
        load_config(session_config({"textgrid": "all.TextGrid", "tier": "w"}), check_files=False)
    with pytest.raises(ConfigError, match=r"the simulated recordings have no TextGrids"):
        load_config(
            {"corpus": {"simulate": True, "segments": {"textgrid": "{stem}.TextGrid", "tier": "w"}}},
            check_files=False,
        )


def test_the_start_up_check_refuses_a_cutoff_at_the_nyquist_frequency_and_unknown_markers(tmp_path):
    long_take(tmp_path / "take.trc")
    table = recordings_table(read_session([tmp_path / "take.trc"]))
    config = load_config(
        {"corpus": {"simulate": False, "recordings": ["take.trc"]}, "alignment": {"method": "none"},
         "cleaning": {"lowpass_hz": {"default": 20, "B": 50, "JAW": 10}}},
        base_dir=tmp_path,
    )
    problems = check_recordings(config, table)
    assert any("config cleaning.lowpass_hz: marker 'JAW' is not in the recordings" in p for p in problems)
    config["cleaning"]["lowpass_hz"] = {"default": 20, "B": 50}
    assert check_recordings(config, table) == [
        "config cleaning.lowpass_hz: the cutoff 50 Hz of marker 'B' is at or above the Nyquist frequency 50 Hz of "
        f"recordings at 100 frames/s ({table['file'][0]}); give a cutoff below 50 Hz"
    ]
    config["cleaning"]["lowpass_hz"] = 20
    assert check_recordings(config, table) == []
