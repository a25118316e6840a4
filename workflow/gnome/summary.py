"""What a run found, in a few lines for the terminal: the session, the models, the claims, where to look.

:func:`run_summary` reads only the files a run of the workflow writes below
``results/`` (``clean/selection.csv``, ``aligned/frames.npz`` or
``clean/frames.npz``, ``evaluation/metrics.csv``, ``evaluation/claims.csv``).
A file that is missing, because the run's targets did not include it, is
left out of the summary without a word; a file that cannot be read is named
in one line instead of its part.  Names (of files, models, markers) are
printed as they are written.
"""

from __future__ import annotations

from pathlib import Path

from .files import read_table
from .frames import Frames

#: The files of ``results/`` the summary reads, relative to it.
SUMMARY_INPUTS = (
    "clean/selection.csv",
    "aligned/frames.npz",
    "clean/frames.npz",
    "evaluation/metrics.csv",
    "evaluation/claims.csv",
)


def report_path(argv):
    """The HTML report a Snakemake command line asks for (``--report FILE`` or ``--report=FILE``), or None."""
    argv = list(argv)
    for index, argument in enumerate(argv):
        if argument == "--report" and index + 1 < len(argv) and not argv[index + 1].startswith("-"):
            return argv[index + 1]
        if argument.startswith("--report="):
            return argument.split("=", 1)[1] or None
    return None


def _plural(count, word):
    return f"{count} {word}" if count == 1 else f"{count} {word}s"


def _kept(selection, kind):
    rows = selection[selection["kind"].astype(str) == kind]
    kept = rows["kept"].astype(str).str.strip().str.lower() == "true"
    return int(kept.sum()), len(rows)


def session_line(results, *, files=None):
    """``session: 1 recording file, 27 of 30 markers kept, 1 of 1 utterance kept, 187 frames`` (parts that exist)."""
    parts = []
    if files is not None:
        parts.append(_plural(len(files), "recording file"))
    selection_file = results / "clean" / "selection.csv"
    if selection_file.is_file():
        selection = read_table(selection_file)
        for kind in ("marker", "utterance"):
            kept, total = _kept(selection, kind)
            parts.append(f"{kept} of {_plural(total, kind)} kept")
    for frames_file in (results / "aligned" / "frames.npz", results / "clean" / "frames.npz"):
        if frames_file.is_file():
            parts.append(_plural(Frames.load(frames_file).n_frames, "frame"))
            break
    return [f"session: {', '.join(parts)}"] if parts else []


def model_lines(results):
    """Each model's variance explained and mean marker error at its full number of components."""
    metrics_file = results / "evaluation" / "metrics.csv"
    if not metrics_file.is_file():
        return []
    metrics = read_table(metrics_file)
    if metrics.empty:
        return []
    width = max(len(str(name)) for name in metrics["model"])
    lines = []
    for name, rows in metrics.groupby("model", sort=False):
        last = rows.loc[rows["components"].idxmax()]
        lines.append(
            f"  {str(name):<{width}}  {100 * float(last['variance_explained']):6.2f} % variance explained, "
            f"{float(last['mean_marker_error_mm']):.3f} mm mean marker error "
            f"({_plural(int(last['components']), 'component')})"
        )
    return ["models:", *lines]


def claims_lines(results):
    """How many claims hold in sample and held out, how many cannot be checked, or why held out could not be."""
    claims_file = results / "evaluation" / "claims.csv"
    if not claims_file.is_file():
        return []
    claims = read_table(claims_file, names=("claim", "holds", "heldout_holds", "heldout_numbers", "heldout_note"))
    n = len(claims)
    holds = claims["holds"].str.strip().str.lower()
    line = f"claims: {int((holds == 'true').sum())} of {n} hold in sample"
    not_possible = int((~holds.isin(["true", "false"])).sum())
    lines = [line + (f", {not_possible} not possible" if not_possible else "")]
    if "heldout_holds" in claims.columns and n:
        held = claims["heldout_holds"].str.strip().str.lower()
        note = claims["heldout_note"].iloc[0] if "heldout_note" in claims.columns else ""
        checked = held.isin(["true", "false"])
        if checked.any():
            how = f" ({note})" if note else ""
            rest = f", {int((~checked).sum())} not possible" if not checked.all() else ""
            lines.append(f"        {int((held == 'true').sum())} of {n} hold held out{rest}{how}")
        else:
            lines.append(f"        held out: {claims['heldout_numbers'].iloc[0]}")
    return lines


def run_summary(results="results", *, files=None, report=None):
    """The summary of a run as text (lines ending in a newline), or "" when the run wrote none of its inputs.

    Parameters
    ----------
    results : path of the run's ``results/`` folder
    files : sequence of str, optional: the recording files of the session
    report : str, optional: the path of the HTML report the run was asked to write

    Each part reads its own file (:data:`SUMMARY_INPUTS`): a missing file
    leaves its part out; one that cannot be read (a truncated table) is named
    with the reason instead.
    """
    results = Path(results)
    lines = []
    for part, arguments in ((session_line, {"files": files}), (model_lines, {}), (claims_lines, {})):
        try:
            lines += part(results, **arguments)
        except (OSError, ValueError, KeyError, TypeError) as error:
            lines.append(f"(a table of {results} could not be read for this summary: {error})")
    if not lines:
        return ""
    if report:
        lines.append(f"report: {report}")
    lines.append(f"results: {results.resolve()}")
    return "".join(f"{line}\n" for line in ["What this run found:", *lines])
