"""The memory a rule declares (Snakemake ``resources: mem_mb``), computed from its inputs.

A rule's memory is the interpreter with its libraries plus what its inputs can grow into.
For the rules that read recording files (``check_session``, ``clean_recordings``) that
growth is bounded by the readers' documented limits (:mod:`gnome.formats._common`): a
reader builds at most ``MAX_COMPRESSION_RATIO`` (32) bytes of values per byte of file
and at most ``MAX_DECODED_BYTES`` (1 GiB) from one file, and a read takes the file's
bytes, what it inflates to and twice the coordinates it returns. So, for recording files
of sizes ``s_1 ... s_n``::

    decoded(s)     = min(32 s, 1 GiB)                         values one file may build
    coordinates(s) = max(decoded(s), 3 s)                     what a read may return (C3D's 16-bit
                                                              integers widen 3 times, uncharged)
    read(s)        = s + decoded(s) + 2 coordinates(s)        one read's peak
    mem_mb         = max(floor_mb, INTERPRETER_MB
                         + (max_i read(s_i) + (1 + work_copies) sum_i coordinates(s_i)) / MiB)

The session's coordinates are all held at once (the recordings are read one file at a
time), and the rule's own work holds ``work_copies`` more (cleaning: about 1.5 measured on
the study's corpus, 4 allowed). The rules that read the workflow's own files (frames, models,
tables) declare ``max(floor_mb, INTERPRETER_MB + copies x their inputs' bytes)``. The floors
are the rules' declared memory for the study's size; the computed part takes over for
larger sessions. A missing input (a dry run, before an earlier rule wrote it) counts as
0 bytes; Snakemake evaluates the declaration again when the job is ready to run.

The declarations are callables Snakemake calls with the job's ``wildcards`` and ``input``;
``workflow/rules/common.smk`` imports them and the rules write, for example,
``mem_mb=recording_memory(floor_mb=2000, work_copies=4)``.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterable

from .formats._common import decoded_limit

__all__ = [
    "INTERPRETER_MB",
    "input_memory",
    "inputs_mem_mb",
    "read_peak_bytes",
    "recording_memory",
    "recordings_mem_mb",
    "returned_bytes",
]

MIB = 1 << 20

#: The interpreter of a rule's script with numpy, scipy, pandas, matplotlib and Snakemake's
#: script preamble, rounded up (measured: 140 to 250 MB resident).
INTERPRETER_MB = 500

#: Bytes of coordinates per byte of file a reader may return without charging them to its
#: limit: C3D's 16-bit integer points (x, y, z and a residual, 8 bytes) become 24 bytes.
UNCHARGED_WIDENING = 3

#: Named inputs that are the rule's code, not its data.
CODE_INPUTS = ("library",)

def returned_bytes(file_bytes: int) -> int:
    """Bytes of coordinates one read of a file of ``file_bytes`` bytes may return."""
    return max(decoded_limit(file_bytes), UNCHARGED_WIDENING * max(int(file_bytes), 0))


def read_peak_bytes(file_bytes: int) -> int:
    """Peak bytes of one read: the file, what it inflates to, twice the returned coordinates."""
    return int(file_bytes) + decoded_limit(file_bytes) + 2 * returned_bytes(file_bytes)


def recordings_mem_mb(file_sizes: Iterable[int], *, floor_mb: int, work_copies: float) -> int:
    """mem_mb of a rule that reads a session of recording files of these sizes (bytes).

    ``work_copies``: copies of the session's coordinates the rule's own work holds beside them.
    """
    sizes = [int(size) for size in file_sizes]
    if not sizes:
        return int(floor_mb)
    held = (1 + work_copies) * sum(returned_bytes(size) for size in sizes)
    estimate = INTERPRETER_MB + (max(read_peak_bytes(size) for size in sizes) + held) / MIB
    return max(int(floor_mb), math.ceil(estimate))


def inputs_mem_mb(file_sizes: Iterable[int], *, floor_mb: int, copies: float) -> int:
    """mem_mb of a rule that holds ``copies`` times its inputs (the workflow's own files)."""
    estimate = INTERPRETER_MB + copies * sum(int(size) for size in file_sizes) / MIB
    return max(int(floor_mb), math.ceil(estimate))


def _size(path) -> int:
    try:
        return os.path.getsize(path)
    except OSError:
        return 0  # not written yet: the declaration is evaluated again before the job runs


def _data_files(input) -> list:
    """The files of a job's ``input`` (a Snakemake Namedlist or a mapping), without the code inputs."""
    if hasattr(input, "items"):
        groups = [value for name, value in input.items() if name not in CODE_INPUTS]
    else:
        groups = [input]
    files = []
    for group in groups:
        files.extend([group] if isinstance(group, (str, os.PathLike)) else list(group))
    return files


def recording_memory(*, floor_mb: int, work_copies: float, name: str = "recordings"):
    """The ``mem_mb`` declaration of a rule whose input ``name`` lists the recording files.

    Returns a callable ``(wildcards, input) -> int`` for ``resources: mem_mb=``; see
    :func:`recordings_mem_mb`.
    """

    def mem_mb(wildcards, input):
        return recordings_mem_mb(
            [_size(path) for path in _data_files({name: input[name]})], floor_mb=floor_mb, work_copies=work_copies
        )

    mem_mb.__name__ = f"recording_memory_{floor_mb}"
    return mem_mb


def input_memory(*, floor_mb: int, copies: float):
    """The ``mem_mb`` declaration of a rule that holds ``copies`` times its data inputs.

    Returns a callable ``(wildcards, input) -> int`` for ``resources: mem_mb=``; see
    :func:`inputs_mem_mb`.
    """

    def mem_mb(wildcards, input):
        return inputs_mem_mb([_size(path) for path in _data_files(input)], floor_mb=floor_mb, copies=copies)

    mem_mb.__name__ = f"input_memory_{floor_mb}"
    return mem_mb
