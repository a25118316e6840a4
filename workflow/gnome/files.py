"""Atomic writing of the workflow's tables and arrays, reading its tables back with names as
strings, and the mesh triangle file. The frames file is :class:`gnome.frames.Frames`."""

from __future__ import annotations

import csv
import os
import re
import socket
import tempfile
from contextlib import contextmanager
from pathlib import Path


def _umask():
    mask = os.umask(0)
    os.umask(mask)
    return mask


# A temporary file of atomic_path is named ".<name>~<host>~<pid>~<8 random>.tmp<suffix>", so
# that a leftover of a killed process can be told from the file of a live one.
_TEMPORARY = re.compile(
    r"^\.(?P<name>.+)~(?P<host>[A-Za-z0-9-]+)~(?P<pid>[0-9]+)~[A-Za-z0-9_]{8}\.tmp(?P<suffix>\.[^.~]*)?$"
)


def _host():
    """This machine's name as it goes in a temporary name: letters, digits and hyphens."""
    name = socket.gethostname().split(".")[0]
    return re.sub(r"[^A-Za-z0-9-]", "-", name)[:63] or "host"


def _alive(pid):
    """Whether a process ``pid`` exists on this machine (True when that cannot be told)."""
    if os.name == "nt":
        # os.kill on Windows ends the process instead of probing it.
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:
        # PermissionError: it exists, owned by someone else.
        return True
    return True


def temporary_owner(path):
    """The ``(host, pid)`` that wrote the temporary file ``path`` of :func:`atomic_path`, or
    None when ``path`` is not named as one."""
    match = _TEMPORARY.match(Path(path).name)
    if match is None:
        return None
    return match["host"], int(match["pid"])


def _leftover(path, host):
    owner = temporary_owner(path)
    return owner is not None and owner[0] == host and owner[1] != os.getpid() and not _alive(owner[1])


def remove_leftovers(folder, *, target=None):
    """Remove the temporary files of :func:`atomic_path` that a killed process left in ``folder``.

    A temporary file is removed only if it was made on this machine by a process that no longer
    exists (its host and process id are in its name), so the file of a job that is still
    writing, here or on another machine, stays. Files of other machines stay too: only a run on
    the machine that wrote them can tell whether their process is gone.

    Parameters
    ----------
    folder : str or path
        Searched with its subfolders; a folder that does not exist has no leftovers.
    target : str or path, optional
        Only the leftovers of this one file (searched in its own folder, not below it).

    Returns
    -------
    removed : list of Path
        In sorted order.
    """
    host = _host()
    if target is not None:
        target = Path(target)
        try:
            names = os.listdir(target.parent)
        except FileNotFoundError:
            return []
        matches = [(name, _TEMPORARY.match(name)) for name in names if name.startswith(f".{target.name}~")]
        candidates = [target.parent / name for name, match in matches if match and match["name"] == target.name]
    else:
        candidates = [
            Path(root) / name for root, _, files in os.walk(folder) for name in files if _TEMPORARY.match(name)
        ]
    removed = []
    for path in sorted(candidates):
        if _leftover(path, host):
            try:
                path.unlink()
            except FileNotFoundError:
                continue
            removed.append(path)
    return removed


@contextmanager
def atomic_path(path):
    """Yield a temporary path beside ``path``; it replaces ``path`` only if the block succeeds.

    The temporary name keeps the suffix of ``path`` (ezc3d, for one, insists on
    ``.c3d``), and the finished file gets the ordinary permissions of a new file.
    The temporary is removed if the block fails; a process killed outright (SIGKILL,
    power loss) cannot remove it, so its name carries the machine and process id
    (:func:`remove_leftovers`), and the leftovers of ``path`` itself are removed here,
    before it is written again.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    remove_leftovers(path.parent, target=path)
    handle, temporary = tempfile.mkstemp(
        dir=path.parent, prefix=f".{path.name}~{_host()}~{os.getpid()}~", suffix=f".tmp{path.suffix}"
    )
    os.close(handle)
    try:
        yield Path(temporary)
        # mkstemp makes the file private (0o600); results are ordinary data.
        os.chmod(temporary, 0o666 & ~_umask())
        os.replace(temporary, path)
    finally:
        Path(temporary).unlink(missing_ok=True)


def write_csv(table, path, *, index=False):
    """Write a DataFrame as CSV with a fixed float format, atomically."""
    with atomic_path(path) as temporary:
        table.to_csv(temporary, index=index, float_format="%.10g", lineterminator="\n")


#: Columns of the workflow's tables (and of the tables a user gives it: intervals, truth,
#: parameters) that hold names: of utterances, markers, recordings, models, components, files,
#: guide sets, folds. :func:`read_table` reads them as text, never as numbers or missing values.
NAME_COLUMNS = (
    "utterance",
    "marker",
    "markers",
    "name",
    "kind",
    "recording",
    "file",
    "model",
    "component_name",
    "articulator",
    "worst_marker",
    "chosen",
    "runner_up",
    "hand_made",
    "guide_set",
    "alignment",
    "fold",
    "claim",
    "method",
    "package",
    "version",
    "sha256",
    "reason",
)

# The strings pandas reads as missing by default; they stay missing in the other columns.
_MISSING = ["", "#N/A", "#N/A N/A", "#NA", "-1.#IND", "-1.#QNAN", "-NaN", "-nan", "1.#IND", "1.#QNAN",
            "<NA>", "N/A", "NA", "NULL", "NaN", "None", "n/a", "nan", "null"]


def read_table(path, *, names=NAME_COLUMNS, index=None):
    """Read a CSV table the workflow wrote (or one a user gives it) with its names as strings.

    The columns named in ``names`` that the file has, and the ``index`` column, are read as
    text exactly as written: ``0021`` stays ``"0021"`` (not 21), ``1e3`` stays ``"1e3"``
    (not 1000.0), and ``nan``, ``NA``, ``true`` or an empty cell stay those strings (not
    missing values or booleans). Every other column is read as pandas reads it (numbers,
    booleans, empty cells and ``NA`` as missing). Header labels, such as the marker columns
    of ``clean/availability.csv``, are always strings as written.

    Parameters
    ----------
    path : str or path
        The CSV file (comma-separated, a header line).
    names : sequence of str
        Columns that hold names; those the file lacks are ignored. The default,
        :data:`NAME_COLUMNS`, covers every table of the workflow.
    index : str, optional
        A column to make the index, read as text (e.g. ``"utterance"``).

    Raises
    ------
    FileNotFoundError
        ``path`` does not exist.
    ValueError
        The file is empty or not readable as CSV, or lacks the ``index`` column.
    """
    import pandas as pd

    path = Path(path)
    try:
        columns = [str(column) for column in pd.read_csv(path, nrows=0).columns]
        text = set(names) | ({index} if index is not None else set())
        if index is not None and index not in columns:
            raise ValueError(f"{path}: has no column {index!r} to index by (columns are: {', '.join(columns)})")
        as_text = [column for column in columns if column in text]
        return pd.read_csv(
            path,
            dtype={column: str for column in as_text},
            keep_default_na=False,
            na_values={column: _MISSING for column in columns if column not in text},
            index_col=index,
        )
    except FileNotFoundError:
        raise FileNotFoundError(f"{path}: no such file") from None
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as error:
        raise ValueError(f"{path}: not a readable CSV table ({error})") from None


def read_triangles(path, *, markers=None):
    """Read a mesh triangle file: one triangle per line, three marker names.

    A file ending in ``.csv`` is comma-separated (a name with a comma or a space in it is
    written in double quotes); any other file is separated by whitespace (spaces or tabs).
    Blank lines and lines starting with ``#`` are skipped; there is no header line. Names are
    taken as written (``0021`` is the marker ``0021``), without surrounding spaces.

    Parameters
    ----------
    path : str or path
    markers : sequence of str, optional
        The model's markers: when given, every name must be one of them.

    Returns
    -------
    triangles : list of [str, str, str]
        In the order of the file.

    Raises
    ------
    ValueError
        Naming the file and line: a line without exactly three names, a triangle that names a
        marker twice, a name that is not one of ``markers``, a file with no triangle.
    """
    path = Path(path)
    try:
        with open(path, encoding="utf-8", newline="") as stream:
            lines = stream.read().splitlines()
    except FileNotFoundError:
        raise ValueError(f"{path}: no such mesh triangle file") from None
    except UnicodeDecodeError as error:
        raise ValueError(f"{path}: not a UTF-8 text file ({error})") from None
    comma = path.suffix.lower() == ".csv"
    known = None if markers is None else {str(name) for name in markers}
    triangles = []
    for number, line in enumerate(lines, start=1):
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        fields = next(csv.reader([line], skipinitialspace=True)) if comma else line.split()
        fields = [field.strip() for field in fields]
        if len(fields) != 3 or not all(fields):
            raise ValueError(f"{path}, line {number}: a triangle names 3 markers, got {line.strip()!r}")
        if len(set(fields)) != 3:
            raise ValueError(f"{path}, line {number}: a triangle names 3 different markers, got {fields}")
        if known is not None:
            for name in fields:
                if name not in known:
                    raise ValueError(
                        f"{path}, line {number}: marker {name!r} is not one of the model's markers "
                        f"(markers are: {', '.join(map(str, markers))})"
                    )
        triangles.append(fields)
    if not triangles:
        raise ValueError(f"{path}: no triangle in the mesh triangle file (one line of three marker names each)")
    return triangles


def write_text(text, path):
    """Write ``text`` (UTF-8, line ends as given) to ``path``, atomically."""
    with atomic_path(path) as temporary:
        with open(temporary, "w", encoding="utf-8", newline="") as stream:
            stream.write(text)


def log_to(path):
    """Send this process's log records, and any uncaught exception, to the file ``path``."""
    import logging
    import sys

    logging.basicConfig(
        filename=path,
        level=logging.INFO,
        format="%(asctime)s %(levelname)s %(message)s",
        force=True,
    )
    logger = logging.getLogger("gnome")
    previous = sys.excepthook

    def hook(kind, value, traceback):
        logger.error("failed: %s: %s", kind.__name__, value, exc_info=(kind, value, traceback))
        previous(kind, value, traceback)

    sys.excepthook = hook
    return logger
