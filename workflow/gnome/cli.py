"""The ``gnome`` command: write a starter config, fit a model, encode recordings to parameters,
decode parameters to markers.

Exit status: 0 done; 1 a data error (a recording, model file, parameters table, options file or
config whose content is wrong, or a file that is missing); 2 a usage error (the command line:
an unknown flag, a malformed ``--option``, a reader option the format does not have, a frame
rate that nothing gives, an output that exists without ``--force``).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

from . import __version__
from .alignment import align_frames, prepare_for_model
from .axes import check_axes
from .clean import clean_session
from .config import ConfigError, cleaning_arguments, load_config, recording_paths
from .files import read_table, write_csv, write_text
from .frames import Frames
from .io import detect_format, write_c3d, write_trc
from .model import Model
from .reading import read_session
from .recording import Recording, RecordingError
from .specs import alignment_from_frames, fit_study_model
from .starter import (
    STILL_TOLERANCE_MM,
    config_text,
    dead_markers,
    marker_movement,
    recordings_entry,
    survey_session,
)

EXIT_OK, EXIT_DATA_ERROR, EXIT_USAGE_ERROR = 0, 1, 2

#: Used when neither a flag nor a config says otherwise.
DEFAULT_MAX_GAP = 10
DEFAULT_COMPONENTS = 6

EXIT_CODES = """exit status:
  0  done
  1  data error: a recording, model file, parameters table, options file or config whose
     content is wrong, or a file that is missing
  2  usage error: the command line (an unknown or malformed flag, a reader option the
     format does not have, a frame rate nothing gives, an output that exists)"""

READING_HELP = """reading (as the workflow reads its corpus):
  --config config.yaml takes corpus.format, corpus.options, corpus.segments, corpus.axes,
  the cleaning section and the alignment section of a session config; paths in it are
  relative to its folder. --format, --options and --option add to or replace those
  settings (--option last). An --option value is YAML: --option channels='{1: TT, 2: UL}',
  --option skip_rows=3, --option allow_empty_markers=true."""

INIT_EXAMPLE = f"""example:
  gnome init pos/0021.pos pos/0022.pos --format pos -o config.yaml
  gnome init take.ema --format table --options mocha-columns.yaml

Reads the recordings and writes a commented starter config.yaml beside which the workflow
runs as it is: the recordings (one glob when they share a folder and an extension), the
format and reader options, the frame rate and the markers as comments, drop_markers for
markers without data (every sample the same, such as unused Carstens channels) and for
markers that hold still, the head reference markers (the rigid set of markers that moves
least) with alignment method kabsch, or method none with the reason, and one guide set
suggested from the data. An existing file is only replaced with --force.

{EXIT_CODES}"""

FIT_EXAMPLE = f"""example:
  gnome fit results/corpus/recordings/*.c3d --guides config.yaml --guide-set paper \\
      --degree 3 --reference-markers RTMP LTMP FHC NSR -o gnome-cubic.json
  gnome fit --config config.yaml --guide-set tongue-and-lips -o tongue.json  # the session's recordings
  gnome fit pos/*.pos --format pos --option channels='{{1: TT, 2: UL, 3: LL}}' -o ema.json
  gnome fit results/aligned/frames.npz --degree 1 -o pca.json       # plain PCA, already aligned

The guide file is YAML: either a list of components (each with name, markers and
optionally axes such as "yz"), or a mapping of guide sets (as config.yaml's guide_sets,
or config.yaml itself), from which --guide-set picks one; with --config and no --guides,
--guide-set picks from the config. Without either the model is plain (every component
from all variables). --components defaults to the guide set's length, else the config's
n_components, else {DEFAULT_COMPONENTS}. A warning names markers that hold no data or hold still.

{READING_HELP}

{EXIT_CODES}"""

ENCODE_EXAMPLE = f"""example:
  gnome encode gnome-cubic.json session/a-d-a.c3d session/i-z-i.c3d -o parameters.csv
  gnome encode results/models/guided-cubic.json new/0031.pos --config config.yaml -o p.csv

Each frame's markers are filled (gaps up to --max-gap frames, by default as when the model
was fitted), aligned onto the head reference stored in the model, and encoded. The CSV has
columns recording (the utterance name), frame, time_s (from the utterance's start) and one
per component; frames with a marker still missing get empty parameters.

{READING_HELP}

{EXIT_CODES}"""

DECODE_EXAMPLE = f"""example:
  gnome decode gnome-cubic.json parameters.csv -o animation.c3d -o animation.trc
  gnome decode gnome-cubic.json jaw-only.csv --rate 100 -o jaw.c3d

The CSV needs one column per component, named as in the model (see gnome encode);
a missing component column counts as zero, so a CSV with only "jaw open/close" moves
the jaw alone. Positions are in the model's head frame, in mm, on the anatomical axes
(x lateral, y anterior, z vertical). The frame rate is --rate, else the steps of a time_s
column (within each recording, as gnome encode writes it); a model file holds no rate, so
without either decoding stops with a usage error.

{EXIT_CODES}"""


class UsageError(Exception):
    """A command line that cannot be run as given (exit status 2)."""


# ------------------------------------------------------------------ arguments


def _option(text):
    """``KEY=VALUE`` of ``--option``, the value parsed as YAML."""
    key, equals, value = text.partition("=")
    key = key.strip()
    if not equals or not key:
        raise argparse.ArgumentTypeError(f"{text!r} is not KEY=VALUE (for example channels='{{1: TT, 2: UL}}')")
    try:
        return key, yaml.safe_load(value)
    except yaml.YAMLError as error:
        raise argparse.ArgumentTypeError(f"{text!r}: the value is not valid YAML ({error})") from None


def _axes(text):
    """The mapping of ``--axes``, YAML such as ``'{lateral: +y, anterior: +x, vertical: +z}'``."""
    try:
        value = yaml.safe_load(text)
    except yaml.YAMLError as error:
        raise argparse.ArgumentTypeError(f"{text!r} is not valid YAML ({error})") from None
    if not isinstance(value, dict):
        raise argparse.ArgumentTypeError(
            f"{text!r} is not a mapping such as '{{lateral: +y, anterior: +x, vertical: +z}}'"
        )
    try:
        return check_axes(value, None, key="--axes")
    except ValueError as error:
        raise argparse.ArgumentTypeError(str(error)) from None


def _read_yaml(path, what):
    path = Path(path)
    try:
        return yaml.safe_load(path.read_text())
    except FileNotFoundError:
        raise ValueError(f"{path}: no such {what}") from None
    except yaml.YAMLError as error:
        raise ValueError(f"{path}: not valid YAML ({error})") from None


def _read_options_file(path):
    document = _read_yaml(path, "options file")
    if document is None:
        return {}
    if not isinstance(document, dict):
        raise ValueError(
            f"{path}: an options file is a mapping of reader options (such as channels: {{1: TT}}), "
            f"got {type(document).__name__}"
        )
    return document


def _read_session_config(path):
    """The complete config of a session config file (:func:`gnome.config.load_config`)."""
    raw = _read_yaml(path, "config file")
    if raw is None:
        raw = {}
    if not isinstance(raw, dict):
        raise ValueError(f"{path}: a config is a mapping of sections (corpus, cleaning, ...), got {type(raw).__name__}")
    try:
        return load_config(raw, base_dir=Path(path).parent)
    except ConfigError as error:
        raise ConfigError([f"{path}: {problem}" for problem in error.problems]) from None


def _guides(args, config):
    """(guide set or None, its name) from --guides, or from the config's guide_sets."""
    if args.guides:
        return _read_guides(args.guides, args.guide_set)
    if args.guide_set is not None:
        if config is None:
            raise UsageError("--guide-set needs --guides FILE or --config FILE to pick the guide set from")
        sets = config.get("guide_sets") or {}
        if args.guide_set not in sets:
            raise ValueError(
                f"{args.config}: has no guide set {args.guide_set!r} (guide sets are: {', '.join(sets) or 'none'})"
            )
        return sets[args.guide_set], args.guide_set
    return None, None


def _read_guides(path, name):
    document = _read_yaml(path, "guide file")
    if isinstance(document, dict) and "guide_sets" in document:
        document = document["guide_sets"]
    if isinstance(document, list):
        return document, name or Path(path).stem
    if isinstance(document, dict):
        if name is None:
            if len(document) != 1:
                raise ValueError(f"{path}: holds guide sets {sorted(document)}; choose one with --guide-set")
            name = next(iter(document))
        if name not in document:
            raise ValueError(f"{path}: has no guide set {name!r} (guide sets are: {', '.join(document)})")
        return document[name], name
    raise ValueError(f"{path}: expected a list of components or a mapping of guide sets")


# ------------------------------------------------------------------ reading as the workflow does


def _relative_to(path, folder):
    path = Path(path)
    return str(path if path.is_absolute() or folder is None else Path(folder) / path)


def _reading(args, config):
    """format, options, segments and axes for read_session: the config's corpus, then the flags."""
    corpus = (config or {}).get("corpus", {})
    folder = Path(args.config).parent if config is not None else None
    options = dict(corpus.get("options") or {})
    if args.options:
        options.update(_read_options_file(args.options))
    options.update(dict(args.option or []))
    segments = corpus.get("segments")
    if segments and segments.get("intervals"):
        segments = {**segments, "intervals": _relative_to(segments["intervals"], folder)}
    return {
        "format": args.format or corpus.get("format"),
        "options": options,
        "segments": segments,
        "axes": args.axes if args.axes is not None else corpus.get("axes"),
    }


def _recording_paths(args, config, given):
    """The recording files: those given, else the config's corpus.recordings (relative to its folder)."""
    if given:
        return list(given)
    if config is None or not config["corpus"]["recordings"]:
        where = "or --config with corpus.recordings"
        if config is not None:
            where = f"{args.config} names no corpus.recordings"
        raise UsageError(f"give the recording files ({where})")
    folder = Path(args.config).parent
    return [_relative_to(path, folder) for path in recording_paths(config, base_dir=folder)]


def _read(paths, reading, args):
    """The session's utterances as :func:`gnome.reading.read_session` reads them."""
    try:
        return read_session(paths, **reading)
    except TypeError as error:
        # A reader option the format does not have: the command line's, or the config's.
        if args.option or args.options:
            raise UsageError(f"{error}; check --option and --options") from None
        raise ValueError(f"{args.config or 'corpus.options'}: {error}") from None


def _cleaning(args, config, reference_markers):
    """Keyword arguments of gnome.clean.clean_session: the config's cleaning section, then the flags."""
    arguments = {"max_gap": DEFAULT_MAX_GAP}
    if config is not None:
        arguments = cleaning_arguments(config)
    if getattr(args, "max_gap", None) is not None:
        arguments["max_gap"] = args.max_gap
    if getattr(args, "drop_markers", None):
        arguments["drop_markers"] = list(dict.fromkeys([*arguments.get("drop_markers", []), *args.drop_markers]))
    # The head reference markers are kept even if that costs utterances, as in the workflow.
    arguments["reference_markers"] = list(reference_markers)
    return arguments


def _alignment(args, config):
    """Keyword arguments of gnome.alignment.align_frames: the config's alignment section, then the flags."""
    arguments = {"method": "none", "reference_markers": []}
    if config is not None:
        alignment = config["alignment"]
        arguments = {
            key: alignment[key]
            for key in (
                "method", "reference_markers", "weights", "reference", "reference_utterance",
                "reference_frame", "residual_threshold_mm", "warn_ratio",
            )
            if key in alignment
        }
    if getattr(args, "reference_markers", None):
        arguments["reference_markers"] = list(args.reference_markers)
        if arguments.get("method", "none") == "none":
            arguments["method"] = "kabsch"
    return arguments


def _warn(command, message):
    print(f"gnome {command}: warning: {message}", file=sys.stderr)


def _warn_about_markers(recordings, paths, reading, dropped):
    """Name the markers that hold no data or hold still, and unnamed Carstens channels."""
    dead = {m: reason for m, reason in dead_markers(recordings).items() if m not in dropped}
    if dead:
        listed = "; ".join(f"{m}: {reason}" for m, reason in dead.items())
        _warn("fit", f"markers without data are in the model ({listed}); drop them with --drop-markers or "
                     "config cleaning.drop_markers")
    first = next(iter(recordings.values()))
    live = [i for i, m in enumerate(first.markers) if m not in dead and m not in dropped]
    coords = np.concatenate([np.asarray(r.coords)[:, live, :] for r in recordings.values()])
    complete = np.all(np.isfinite(coords), axis=(1, 2))
    if complete.sum() > 1:
        movement = marker_movement(coords[complete])
        still = [first.markers[i] for i, value in zip(live, movement) if value < STILL_TOLERANCE_MM]
        if still:
            _warn("fit", f"markers that hold still (RMS movement below {STILL_TOLERANCE_MM:g} mm) are in the model: "
                         f"{', '.join(still)}; head sensors of head-corrected data hold nothing for a model, drop them "
                         "with --drop-markers")
    carstens = all((reading["format"] or detect_format(path)) == "pos" for path in paths)
    if carstens and "channels" not in reading["options"]:
        _warn("fit", f"the channels have the reader's names ({', '.join(first.markers)}); name the sensors with "
                     "--option channels='{1: TT, 2: UL, ...}' (only named channels are read)")


# ------------------------------------------------------------------ commands


def _init(args):
    output = Path(args.output)
    if output.is_dir():
        raise UsageError(f"-o {output} is a folder; give the config file's name")
    if output.exists() and not args.force:
        raise UsageError(f"{output} exists; choose another file with -o, or replace it with --force")
    reading = _reading(args, None)
    formats = {reading["format"] or detect_format(path) for path in args.recordings}
    format = reading["format"] or (formats.pop() if len(formats) == 1 else None)
    recordings = _read(args.recordings, {**reading, "format": format}, args)
    # The schema's defaults for cleaning and alignment (method none needs no markers).
    defaults = load_config({"alignment": {"method": "none"}}, check_files=False)
    survey = survey_session(
        recordings,
        cleaning=_cleaning(args, defaults, ()),
        alignment={k: v for k, v in _alignment(args, defaults).items() if k not in ("method", "reference_markers")},
    )
    base = output.parent
    text = config_text(
        survey,
        recordings=recordings_entry(args.recordings, base_dir=base),
        format=format,
        options=reading["options"],
        axes=reading["axes"],
        sources=[recordings_entry([path], base_dir=base)[0] for path in args.recordings],
    )
    # The file must be a config the workflow runs as it is.
    load_config(yaml.safe_load(text), base_dir=base)
    write_text(text, output)
    print(
        f"{output}: {len(survey.markers)} markers ({len(survey.drop_markers)} dropped), alignment "
        f"{survey.method}{' on ' + ', '.join(survey.head_markers) if survey.head_markers else ''}, "
        f"guide set 'suggested' of {len(survey.guides)} components"
    )


def _fit(args):
    config = _read_session_config(args.config) if args.config else None
    guide_set, guide_set_name = _guides(args, config)
    if len(args.inputs) == 1 and args.inputs[0].endswith(".npz"):
        if args.format or args.option or args.options or args.axes is not None:
            raise UsageError("--format, --option, --options and --axes read recordings; a frames file is read as it is")
        frames = Frames.load(args.inputs[0])
        coords, markers = frames.coords, frames.markers.tolist()
        alignment = alignment_from_frames(frames)
        max_gap = args.max_gap if args.max_gap is not None else DEFAULT_MAX_GAP
    else:
        paths = _recording_paths(args, config, args.inputs)
        reading = _reading(args, config)
        recordings = _read(paths, reading, args)
        aligning = _alignment(args, config)
        cleaning = _cleaning(args, config, aligning["reference_markers"])
        _warn_about_markers(recordings, paths, reading, set(cleaning.get("drop_markers", [])))
        session = clean_session(recordings, **cleaning)
        aligned = align_frames(session.coords, session.markers, session.utterance, session.frame, **aligning)
        coords, markers, alignment = aligned["aligned"], session.markers, aligned["alignment"]
        max_gap = cleaning["max_gap"]
    n_components = args.components
    if n_components is None:
        if guide_set is not None:
            n_components = len(guide_set)
        elif config is not None:
            n_components = config["n_components"]
        else:
            n_components = DEFAULT_COMPONENTS
    model, axes = fit_study_model(
        coords,
        markers,
        degree=args.degree,
        n_components=n_components,
        guide_set=guide_set,
        guide_set_name=f"guide set {guide_set_name!r}",
    )
    model.save(
        args.output,
        markers=markers,
        n_dims=coords.shape[2],
        guide_axes=axes,
        extra={"guide_set": guide_set_name, "alignment": alignment, "max_gap_frames": max_gap},
    )
    print(f"{args.output}: {len(model.directions_)} components, variance explained "
          f"{model.variance_explained_[-1]:.4f} on {coords.shape[0]} frames")


def _encode(args):
    config = _read_session_config(args.config) if args.config else None
    model = Model.load(args.model)
    paths = _recording_paths(args, config, args.recordings)
    max_gap = args.max_gap
    if max_gap is None and getattr(model, "max_gap_frames_", None) is None and config is not None:
        max_gap = config["cleaning"]["max_gap_frames"]
    recordings = _read(paths, _reading(args, config), args)
    tables = []
    for name, recording in recordings.items():
        coords, usable = prepare_for_model(model, recording, max_gap=max_gap)
        scores = np.full((coords.shape[0], len(model.directions_)), np.nan)
        if usable.any():
            scores[usable] = model.transform(coords[usable].reshape(int(usable.sum()), -1))
        table = pd.DataFrame(scores, columns=model.component_names_)
        table.insert(0, "time_s", np.arange(len(table)) / recording.rate_hz)
        table.insert(0, "frame", np.arange(len(table)))
        table.insert(0, "recording", name)
        tables.append(table)
        if not usable.all():
            print(f"{recording.source or name}: {int((~usable).sum())} of {len(usable)} frames lack a model marker",
                  file=sys.stderr)
    write_csv(pd.concat(tables, ignore_index=True), args.output)
    print(f"{args.output}: {sum(len(t) for t in tables)} frames of {len(tables)} recordings")


def _rate_from_times(table):
    """(rate in Hz or None, why not) from a parameters table's time_s column, step by step within each recording."""
    if "time_s" not in table.columns:
        return None, "has no time_s column"
    times = pd.to_numeric(table["time_s"], errors="coerce").to_numpy(dtype=float)
    groups = table["recording"].to_numpy() if "recording" in table.columns else np.zeros(len(table))
    steps = []
    for group in dict.fromkeys(groups.tolist()):
        steps.append(np.diff(times[groups == group]))
    steps = np.concatenate(steps) if steps else np.empty(0)
    if steps.size == 0:
        return None, "has too few rows in time_s for a step"
    if not np.all(np.isfinite(steps)) or not np.all(steps > 0):
        return None, "has a time_s column that is not increasing numbers within each recording"
    return float(1.0 / np.median(steps)), None


def _decode(args):
    model = Model.load(args.model)
    try:
        table = read_table(args.parameters, names=("recording",))
    except FileNotFoundError:
        raise ValueError(f"{args.parameters}: no such parameters file") from None
    names = model.component_names_
    known = [name for name in names if name in table.columns]
    if not known:
        raise ValueError(
            f"{args.parameters}: has no column named after a component of {args.model} "
            f"(components are: {', '.join(names)})"
        )
    rate = args.rate
    if rate is None:
        # A model file holds no frame rate (docs/model-file.md): the table must give it.
        rate, why_not = _rate_from_times(table)
        if rate is None:
            raise UsageError(f"the frame rate is unknown: {args.parameters} {why_not}; give it with --rate HZ")
    if not np.isfinite(rate) or rate <= 0:
        raise UsageError(f"--rate must be a positive number of frames per second, got {rate:g}")
    scores = np.zeros((len(table), len(names)))
    for k, name in enumerate(names):
        if name in table.columns:
            scores[:, k] = pd.to_numeric(table[name], errors="coerce").to_numpy(dtype=float)
    rows = np.isfinite(scores).all(axis=1)
    positions = np.full((len(table), model.n_vars_), np.nan)
    if rows.any():
        positions[rows] = model.inverse_transform(scores[rows])
    markers = model.markers_ or [f"m{i + 1}" for i in range(model.n_vars_ // model.n_dims_)]
    recording = Recording(
        positions.reshape(len(table), len(markers), model.n_dims_), list(markers), rate, source=args.parameters
    )
    for output in args.output:
        if Path(output).suffix.lower() not in (".c3d", ".trc"):
            raise UsageError(f"-o {output}: give a .c3d or .trc file name")
    for output in args.output:
        (write_c3d if Path(output).suffix.lower() == ".c3d" else write_trc)(output, recording)
        print(f"{output}: {len(table)} frames of {len(markers)} markers at {rate:g} Hz")


# ------------------------------------------------------------------ parser


def _reading_arguments(parser, *, config=True):
    group = parser.add_argument_group("reading")
    if config:
        group.add_argument("--config", help="session config.yaml: corpus, cleaning and alignment as the workflow's")
    group.add_argument("--format", choices=("c3d", "trc", "vicon-csv", "pos", "mview", "table"),
                       help="format of the recordings (default: detected from each file)")
    group.add_argument("--option", type=_option, action="append", metavar="KEY=VALUE",
                       help="a reader option, the value as YAML (repeatable)")
    group.add_argument("--options", metavar="FILE.yaml", help="reader options as a YAML mapping")
    group.add_argument("--axes", type=_axes, metavar="MAPPING",
                       help="which recording axis points lateral, anterior, vertical, as YAML "
                            "'{lateral: +y, anterior: +x, vertical: +z}' (default: the format's)")


def build_parser():
    parser = argparse.ArgumentParser(
        prog="gnome",
        description="Guided non-linear articulatory models of speech motion capture (gnoME).",
        epilog=EXIT_CODES,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"gnome {__version__}")
    commands = parser.add_subparsers(dest="command", required=True)

    def command(name, help, epilog):
        sub = commands.add_parser(name, help=help, epilog=epilog, formatter_class=argparse.RawDescriptionHelpFormatter)
        sub.set_defaults(parser=sub)
        return sub

    init = command("init", "write a starter config.yaml from recordings", INIT_EXAMPLE)
    init.add_argument("recordings", nargs="+", help="the recording files of one session")
    init.add_argument("-o", "--output", default="config.yaml", help="the config to write (default config.yaml)")
    init.add_argument("--force", action="store_true", help="replace the output file if it exists")
    _reading_arguments(init, config=False)
    init.set_defaults(run=_init, config=None)

    fit = command("fit", "fit a model to recordings or a frames file", FIT_EXAMPLE)
    fit.add_argument("inputs", nargs="*",
                     help="recording files of one session (default: the config's), or one frames .npz")
    fit.add_argument("-o", "--output", required=True, help="the model file to write (.json)")
    fit.add_argument("--guides", help="YAML guide set file (omit for a plain model)")
    fit.add_argument("--guide-set", help="which guide set of the guide file, or of --config")
    fit.add_argument("--degree", type=int, default=3, help="polynomial degree, 1 (linear) to 5 (default 3)")
    fit.add_argument("--components", type=int, default=None, help="number of components (default: see below)")
    fit.add_argument("--reference-markers", nargs="+", default=None,
                     help="head reference markers (default: the config's; without: no head alignment)")
    fit.add_argument("--max-gap", type=int, default=None,
                     help=f"longest gap in frames filled by interpolation (default: the config's, "
                          f"else {DEFAULT_MAX_GAP})")
    fit.add_argument("--drop-markers", nargs="+", default=None, help="markers left out (added to the config's)")
    _reading_arguments(fit)
    fit.set_defaults(run=_fit)

    encode = command("encode", "encode recordings to per-frame parameters (CSV)", ENCODE_EXAMPLE)
    encode.add_argument("model", help="model file (.json)")
    encode.add_argument("recordings", nargs="*", help="recording files (default: the config's)")
    encode.add_argument("-o", "--output", required=True, help="parameters CSV to write")
    encode.add_argument("--max-gap", type=int, default=None,
                        help="longest gap filled (default: as when the model was fitted)")
    _reading_arguments(encode)
    encode.set_defaults(run=_encode)

    decode = command("decode", "decode parameters (CSV) to marker positions (C3D, TRC)", DECODE_EXAMPLE)
    decode.add_argument("model", help="model file (.json)")
    decode.add_argument("parameters", help="parameters CSV, as gnome encode writes")
    decode.add_argument("-o", "--output", required=True, action="append", help="output .c3d or .trc (repeatable)")
    decode.add_argument("--rate", type=float, default=None,
                        help="frame rate in Hz (default: from the steps of the time_s column)")
    decode.set_defaults(run=_decode)
    return parser


def main(argv=None):
    """Run the command; returns the exit status (usage errors exit 2 through argparse)."""
    args = build_parser().parse_args(argv)
    try:
        args.run(args)
    except UsageError as error:
        args.parser.error(str(error))
    except (ValueError, RecordingError, ConfigError, OSError) as error:
        print(f"gnome {args.command}: error: {error}", file=sys.stderr)
        return EXIT_DATA_ERROR
    return EXIT_OK


if __name__ == "__main__":
    sys.exit(main())
