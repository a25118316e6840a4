"""The rules' declared memory (gnome.resources): the formula, its inputs, and that every rule uses it.

That a read at the readers' limits stays within the reading rules' declarations is measured in
tests/unit/test_hostile_files.py.
"""

import re
from pathlib import Path

import pytest

from gnome.formats._common import MAX_COMPRESSION_RATIO, MAX_DECODED_BYTES
from gnome.resources import (
    INTERPRETER_MB,
    input_memory,
    inputs_mem_mb,
    read_peak_bytes,
    recording_memory,
    recordings_mem_mb,
    returned_bytes,
)

MIB = 1 << 20
RULES = Path(__file__).resolve().parents[2] / "workflow" / "rules"


def test_a_read_is_bounded_by_the_ratio_below_the_cap_and_by_the_cap_above():
    assert returned_bytes(MIB) == MAX_COMPRESSION_RATIO * MIB
    assert read_peak_bytes(MIB) == MIB + 3 * MAX_COMPRESSION_RATIO * MIB
    # Past 32 MiB of file the 1 GiB cap holds, until C3D's 3-fold widening passes it.
    assert returned_bytes(100 * MIB) == MAX_DECODED_BYTES
    assert returned_bytes(1024 * MIB) == 3 * 1024 * MIB
    assert read_peak_bytes(100 * MIB) == 100 * MIB + 3 * MAX_DECODED_BYTES


def test_a_session_holds_every_file_and_its_work_beside_the_largest_read():
    sizes = [MIB, 2 * MIB, 3 * MIB]
    held = (1 + 4) * MAX_COMPRESSION_RATIO * sum(sizes)
    expected = INTERPRETER_MB + (read_peak_bytes(3 * MIB) + held) / MIB
    assert recordings_mem_mb(sizes, floor_mb=100, work_copies=4) == int(expected) + (expected % 1 > 0)
    # Small sessions get the floor.
    assert recordings_mem_mb([1000, 2000], floor_mb=2000, work_copies=4) == 2000
    assert recordings_mem_mb([], floor_mb=1000, work_copies=1) == 1000


def test_the_workflows_own_files_count_copies_times_their_size():
    assert inputs_mem_mb([10 * MIB, 5 * MIB], floor_mb=100, copies=16) == INTERPRETER_MB + 16 * 15
    assert inputs_mem_mb([10 * MIB], floor_mb=1000, copies=16) == 1000


def test_the_declarations_read_the_job_inputs_and_count_missing_files_as_empty(tmp_path):
    recording = tmp_path / "take.c3d"
    recording.write_bytes(bytes(4 * MIB))
    frames = tmp_path / "frames.npz"
    frames.write_bytes(bytes(40 * MIB))
    code = tmp_path / "script.py"
    code.write_bytes(bytes(100 * MIB))  # the code inputs do not count
    memory = recording_memory(floor_mb=1000, work_copies=4)
    job_input = {"recordings": [str(recording), str(tmp_path / "not-yet.c3d")], "library": [str(code)]}
    assert memory({}, job_input) == recordings_mem_mb([4 * MIB, 0], floor_mb=1000, work_copies=4)
    assert memory({}, job_input) > 1000
    memory = input_memory(floor_mb=1000, copies=16)
    assert memory({}, {"frames": str(frames), "library": [str(code)]}) == INTERPRETER_MB + 16 * 40
    assert memory({}, {"frames": str(tmp_path / "missing.npz")}) == 1000


def rule_blocks():
    text = "".join(path.read_text() for path in sorted(RULES.glob("*.smk")))
    return dict(re.findall(r"^rule (\w+):\n(.*?)(?=^rule |\Z)", text, re.M | re.S))


@pytest.mark.parametrize("name, block", sorted(rule_blocks().items()))
def test_every_rule_that_runs_code_computes_its_memory(name, block):
    if not re.search(r"^    (script|shell|run|notebook):", block, re.M):
        return  # a target rule: nothing runs
    memory = re.search(r"^        mem_mb=(\w+)\(floor_mb=(\d+), (work_copies|copies)=(\d+)\),$", block, re.M)
    assert memory, f"rule {name}: mem_mb must be recording_memory(...) or input_memory(...)"
    inputs = re.search(r"^    input:\n((?:        .*\n)*)", block, re.M)
    reads_recordings = inputs is not None and re.search(r"^        recordings=", inputs.group(1), re.M) is not None
    assert (memory.group(1) == "recording_memory") == reads_recordings, name
    assert (memory.group(3) == "work_copies") == reads_recordings, name
