"""The environment is pinned: the lock file (constraints.txt) agrees with pyproject.toml's ranges,
pins the whole dependency tree, is what this environment has installed, and is what every install
command uses; no second, untested route (a conda environment per rule) is left."""

from __future__ import annotations

import re
import tomllib
from importlib import metadata
from pathlib import Path

import pytest
from packaging.markers import default_environment
from packaging.requirements import Requirement
from packaging.utils import canonicalize_name
from packaging.version import Version

REPO = Path(__file__).resolve().parents[2]
LOCK = REPO / "constraints.txt"
PROJECT = "gnome-workflow"
#: The platform the lock is resolved for: its --python-version and --python-platform.
TARGET = {
    **default_environment(),
    "python_version": "3.11",
    "python_full_version": "3.11.0",
    "implementation_name": "cpython",
    "platform_python_implementation": "CPython",
    "os_name": "posix",
    "sys_platform": "linux",
    "platform_system": "Linux",
    "platform_machine": "x86_64",
}
PIN = re.compile(r"(?P<name>[A-Za-z0-9](?:[A-Za-z0-9._-]*[A-Za-z0-9])?)==(?P<version>[^\s;#]+)")
REINSTALL = "pip install -c constraints.txt -e \".[test]\""


def read_lock(text: str) -> dict[str, Version]:
    """The pins of a lock file, by normalized name: only 'name==version' lines and comments."""
    pins = {}
    for number, line in enumerate(text.splitlines(), start=1):
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        match = PIN.fullmatch(line.strip())
        if match is None:
            raise ValueError(f"constraints.txt, line {number}: expected 'name==version', got {line.strip()!r}")
        name = canonicalize_name(match["name"])
        if name in pins:
            raise ValueError(f"constraints.txt, line {number}: {name} is pinned twice")
        pins[name] = Version(match["version"])
    return pins


def declared() -> list[Requirement]:
    """The runtime dependencies and the [test] extra of pyproject.toml, for the lock's platform."""
    project = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]
    requirements = [Requirement(text) for text in (*project["dependencies"], *project["optional-dependencies"]["test"])]
    return [requirement for requirement in requirements if requirement.marker is None or requirement.marker.evaluate(TARGET)]


def dependency_tree(requirements: list[Requirement]) -> set[str]:
    """Every distribution the requirements need, by the installed distributions' metadata."""
    needed, done = set(), set()
    todo = [(canonicalize_name(requirement.name), {""} | requirement.extras) for requirement in requirements]
    while todo:
        name, extras = todo.pop()
        needed.add(name)
        for extra in sorted(extras):
            if (name, extra) in done:
                continue
            done.add((name, extra))
            try:
                requires = metadata.requires(name) or []
            except metadata.PackageNotFoundError:
                pytest.fail(f"{name} is needed but not installed; install the lock with {REINSTALL}")
            for text in requires:
                requirement = Requirement(text)
                if requirement.marker is None or requirement.marker.evaluate({**TARGET, "extra": extra}):
                    todo.append((canonicalize_name(requirement.name), {""} | requirement.extras))
    return needed


def test_read_lock_takes_exact_pins_and_refuses_anything_else():
    text = "# made by a command\nNumPy==2.4.6\n    # via gnome-workflow\nruamel.yaml==0.18.6\n"
    assert read_lock(text) == {"numpy": Version("2.4.6"), "ruamel-yaml": Version("0.18.6")}
    with pytest.raises(ValueError, match=r"line 2: expected 'name==version', got 'numpy>=2'"):
        read_lock("# header\nnumpy>=2\n")
    with pytest.raises(ValueError, match="line 2: numpy is pinned twice"):
        read_lock("numpy==2.4.6\nNumPy==2.4.5\n")


def test_every_declared_dependency_is_pinned_within_its_range():
    pins = read_lock(LOCK.read_text())
    requirements = declared()
    assert {"numpy", "numba", "llvmlite", "snakemake", "pytest"} <= {canonicalize_name(r.name) for r in requirements}
    for requirement in requirements:
        name = canonicalize_name(requirement.name)
        assert name in pins, f"pyproject.toml declares {requirement}, constraints.txt does not pin {name}"
        assert requirement.specifier.contains(pins[name], prereleases=True), (
            f"constraints.txt pins {name}=={pins[name]}, outside pyproject.toml's range {requirement}"
        )


def test_the_lock_pins_exactly_the_dependency_tree():
    """No pin missing (an unpinned package would float) and none stale (left from a dependency
    removed since)."""
    pins = set(read_lock(LOCK.read_text()))
    tree = dependency_tree(declared()) - {PROJECT}
    assert not tree - pins, f"needed but not pinned in constraints.txt: {sorted(tree - pins)}"
    assert not pins - tree, f"pinned in constraints.txt but needed by nothing declared: {sorted(pins - tree)}"


def test_this_environment_has_the_locked_versions_installed():
    wrong = []
    for name, version in read_lock(LOCK.read_text()).items():
        try:
            installed = metadata.version(name)
        except metadata.PackageNotFoundError:
            wrong.append(f"{name}: not installed, the lock pins {version}")
            continue
        if Version(installed) != version:
            wrong.append(f"{name}: {installed} installed, the lock pins {version}")
    assert not wrong, f"this environment differs from constraints.txt (reinstall with {REINSTALL}):\n" + "\n".join(wrong)


def locking_command() -> str:
    """The command written at the top of the lock file by the tool that made it."""
    header = LOCK.read_text().splitlines()[:2]
    assert header[0] == "# This file was autogenerated by uv via the following command:", header
    return header[1].removeprefix("#").strip()


def test_the_lock_records_the_documented_command_that_made_it():
    command = locking_command()
    assert command.startswith("uv pip compile pyproject.toml --extra test ")
    for option in ("--python-version 3.11", "--python-platform x86_64-unknown-linux-gnu", "--exclude-newer ", "-o constraints.txt"):
        assert option in command, (option, command)
    assert command in (REPO / "docs/environment.md").read_text(), "docs/environment.md must give the command of the lock"


def test_every_install_command_uses_the_lock():
    readme = (REPO / "README.md").read_text()
    blocks = re.findall(r"```sh\n(.*?)```", readme, flags=re.S)[:2]
    assert len(blocks) == 2, "the README opens with two commands"
    assert ".venv/bin/pip install -c constraints.txt -e . &&" in blocks[0]
    assert '.venv/bin/pip install -c constraints.txt -e ".[test]" &&' in blocks[1]
    assert '.venv/bin/pip install -q -c constraints.txt -e ".[test]"' in (REPO / ".ci/run").read_text()


def test_no_rule_declares_a_conda_environment():
    """The pip install from the lock is the one route; a conda file per rule would be a second one
    that nothing tests."""
    files = [REPO / "Snakefile", *sorted((REPO / "workflow/rules").glob("*.smk"))]
    declaring = [f"{path.relative_to(REPO)}:{number}" for path in files
                 for number, line in enumerate(path.read_text().splitlines(), start=1) if line.strip() == "conda:"]
    assert not declaring, f"conda directives: {declaring}"
    assert not (REPO / "workflow/envs").exists()
