"""The temporary files of atomic writes: named after the machine and process that write them,
and removed after a kill only when that process is gone."""

import os
import socket
import subprocess
import sys

import pytest

from gnome import files
from gnome.files import atomic_path, remove_leftovers, temporary_owner, write_text


def dead_pid():
    """The id of a process that has ended (and been reaped)."""
    process = subprocess.Popen([sys.executable, "-c", "pass"])
    process.wait()
    return process.pid


def leftover(folder, name, *, host=None, pid=None, token="abcd_123"):
    """A file named as atomic_path names its temporary, as a killed process leaves it."""
    host = files._host() if host is None else host
    pid = dead_pid() if pid is None else pid
    path = folder / f".{name}~{host}~{pid}~{token}.tmp{os.path.splitext(name)[1]}"
    path.write_text("half a file")
    return path


def test_the_temporary_name_holds_the_suffix_the_host_and_the_process(tmp_path):
    with atomic_path(tmp_path / "model.c3d") as temporary:
        assert temporary.parent == tmp_path
        assert temporary.name.startswith(".model.c3d~")
        assert temporary.suffix == ".c3d"
        assert temporary_owner(temporary) == (files._host(), os.getpid())
        temporary.write_bytes(b"data")
    assert sorted(path.name for path in tmp_path.iterdir()) == ["model.c3d"]


def test_the_host_is_letters_digits_and_hyphens(monkeypatch):
    monkeypatch.setattr(socket, "gethostname", lambda: "node_7.cluster.example.org")
    assert files._host() == "node-7"
    monkeypatch.setattr(socket, "gethostname", lambda: "")
    assert files._host() == "host"


@pytest.mark.parametrize(
    "name",
    ["a.svg", ".a.svg", ".a.svg.1234.140.0.tmp", ".a.svg~vm~12x~abcd1234.tmp.svg", ".a.svg~vm~12~abc.tmp.svg"],
)
def test_other_names_are_not_temporaries(name):
    assert temporary_owner(name) is None


def test_a_leftover_of_a_process_that_is_gone_is_removed(tmp_path):
    (tmp_path / "figures" / "fig3").mkdir(parents=True)
    gone = leftover(tmp_path / "figures" / "fig3", "guided-cubic.svg")
    also_gone = leftover(tmp_path, "metrics.csv")
    kept = [tmp_path / "metrics.csv", tmp_path / ".hidden", tmp_path / ".metrics.csv.1.2.3.tmp"]
    for path in kept:
        path.write_text("not a temporary")
    assert remove_leftovers(tmp_path) == sorted([gone, also_gone])
    assert sorted(path for path in tmp_path.rglob("*") if path.is_file()) == sorted(kept)


def test_the_file_of_a_live_process_or_of_another_machine_stays(tmp_path):
    live = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        writing = leftover(tmp_path, "a.svg", pid=live.pid)
        mine = leftover(tmp_path, "b.svg", pid=os.getpid())
        elsewhere = leftover(tmp_path, "c.svg", host=files._host() + "-other")
        assert remove_leftovers(tmp_path) == []
        assert writing.exists() and mine.exists() and elsewhere.exists()
    finally:
        live.kill()
        live.wait()
    assert remove_leftovers(tmp_path) == [writing]


def test_writing_a_file_removes_its_own_leftovers_only(tmp_path):
    own = leftover(tmp_path, "table.csv")
    longer_name = leftover(tmp_path, "table.csv.csv")
    other = leftover(tmp_path, "other.csv")
    write_text("a,b\n", tmp_path / "table.csv")
    assert not own.exists()
    assert longer_name.exists() and other.exists()
    assert remove_leftovers(tmp_path, target=tmp_path / "table.csv.csv") == [longer_name]
    assert remove_leftovers(tmp_path / "missing") == []
    assert remove_leftovers(tmp_path, target=tmp_path / "missing" / "x.csv") == []


def test_a_failed_block_leaves_neither_file(tmp_path):
    with pytest.raises(RuntimeError, match="renderer failed"):
        with atomic_path(tmp_path / "fig.png") as temporary:
            temporary.write_bytes(b"half")
            raise RuntimeError("renderer failed")
    assert list(tmp_path.iterdir()) == []


def test_a_figure_is_written_through_a_named_temporary(tmp_path, monkeypatch):
    from matplotlib.figure import Figure

    from gnome.figures.style import save_figure

    seen = []
    original = Figure.savefig

    def savefig(self, stream, **settings):
        seen.extend(temporary_owner(name) for name in os.listdir(tmp_path) if name.startswith("."))
        return original(self, stream, **settings)

    monkeypatch.setattr(Figure, "savefig", savefig)
    figure = Figure()
    figure.add_subplot().plot([0, 1], [1, 0])
    save_figure(figure, tmp_path / "f.png", tmp_path / "f.svg")
    assert seen == [(files._host(), os.getpid())] * 2
    assert sorted(path.name for path in tmp_path.iterdir()) == ["f.png", "f.svg"]
