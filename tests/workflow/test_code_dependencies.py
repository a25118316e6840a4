"""The library files a rule depends on are computed from its script's imports, and they are
inputs by paths that survive a copy of the project.

The static import walk (gnome._imports) is checked on a made-up package and against what the
scripts really import. Then, in a copy of the checkout with a small finished run inside it
(tests/checkout_run.py, shared with test_rule_inputs.py), forced dry runs show every job's
inputs, of that run and of the same study on the simulated corpus (which adds simulate_corpus,
a rule recordings of one's own do not need): each library file must be an input of every job of exactly the rules whose script reaches it. Three files are then changed in turn (the one the
most rules reach, one the fewest reach, one none reaches): `snakemake -n` must plan every job
of exactly those rules, and after them only what depends on their outputs. A copy of the whole
checkout, and a project folder outside the checkout copied to a sibling folder, must plan
nothing, and a change to the code must still reach the copy's rules.
"""

import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from checkout_run import PROJECT_FILES, SIMULATED_FILE, copy_run, snakemake

from gnome._imports import ImportWalkError, input_path, reached_files

REPO = Path(__file__).resolve().parents[2]
RULES = REPO / "workflow" / "rules"
PACKAGE = REPO / "workflow" / "gnome"
SCHEMAS = REPO / "workflow" / "schemas"

def library_files():
    """Every file of the library and of the schemas folder, relative to the checkout."""
    files = []
    for root in (PACKAGE, SCHEMAS):
        for path in sorted(root.rglob("*")):
            if path.is_file() and "__pycache__" not in path.parts and path.suffix != ".pyc":
                files.append(path.relative_to(REPO).as_posix())
    return files


def rule_sources(rules_folder):
    """rule name -> (the path its library input names, the path of its script or notebook)."""
    sources = {}
    for smk in sorted(Path(rules_folder).glob("*.smk")):
        for block in re.split(r"(?m)^(?=rule |checkpoint )", smk.read_text())[1:]:
            name = re.match(r"(?:rule|checkpoint) (\w+):", block).group(1)
            library = re.search(r'^        library=library\("([^"]+)"\),$', block, re.M)
            script = re.search(r'^    (?:script|notebook):\n        "([^"]+)"$', block, re.M)
            sources[name] = (library and library.group(1), script and script.group(1))
    return sources


def reached(script, package=PACKAGE, schemas=SCHEMAS):
    return reached_files(script, package, data_folders=[schemas])


# ----------------------------------------------------------------------- the import walk
def write_package(root):
    """A package `gnome` with every kind of import, and a script and a notebook that use it."""
    files = {
        "gnome/__init__.py": "from .core import Thing\n",
        "gnome/core.py": "import numpy as np\nfrom . import base\n\nclass Thing:\n    pass\n",
        "gnome/base.py": "VALUE = 1\n",
        "gnome/lazy.py": "def run():\n    from .deep.leaf import x\n    return x\n",
        "gnome/deep/__init__.py": "",
        "gnome/deep/leaf.py": "from ..base import VALUE as x\n",
        "gnome/reader.py": (
            "from importlib import resources\n\n"
            "def page():\n    return resources.files('gnome').joinpath('page.html').read_text()\n"
        ),
        "gnome/page.html": "<p></p>\n",
        "gnome/schema_user.py": "SCHEMA = 'thing.schema.json'\n",
        "gnome/dynamic.py": "import importlib\nmodule = importlib.import_module('gnome.base')\n",
        "gnome/unused.py": "import gnome.core\n",
        "gnome/nested.py": "import gnome.deep.leaf as leaf\n",
        "schemas/thing.schema.json": "{}\n",
        "schemas/other.schema.json": "{}\n",
        "scripts/attribute.py": "from gnome import Thing\n",
        "scripts/lazy.py": "try:\n    from gnome.lazy import run\nexcept ImportError:\n    raise\n",
        "scripts/modules.py": "from gnome import reader, schema_user\nimport os\n",
        "scripts/nested.py": "import gnome.nested\n",
        "scripts/dynamic.py": "from gnome.dynamic import module\n",
        "scripts/nothing.py": "import json\nfrom . import sibling\n",
    }
    for name, text in files.items():
        (root / name).parent.mkdir(parents=True, exist_ok=True)
        (root / name).write_text(text)
    notebook = {
        "cells": [
            {"cell_type": "markdown", "source": ["import gnome.unused\n"]},
            {"cell_type": "code", "source": ["%matplotlib inline\n", "!ls\n", "from gnome import lazy\n"]},
        ]
    }
    (root / "scripts/audit.ipynb").write_text(json.dumps(notebook))
    return root / "gnome"


def names(paths, root):
    return sorted(Path(path).relative_to(root).as_posix() for path in paths)


@pytest.mark.parametrize(
    "script, expected",
    [
        # An attribute of the package: the package's __init__ and what it imports.
        ("attribute.py", ["gnome/__init__.py", "gnome/base.py", "gnome/core.py"]),
        # A function-level import, inside a try, reaching a subpackage and a `..` import.
        (
            "lazy.py",
            ["gnome/__init__.py", "gnome/base.py", "gnome/core.py", "gnome/deep/__init__.py",
             "gnome/deep/leaf.py", "gnome/lazy.py"],
        ),
        # Modules by `from gnome import`, and the data files they name.
        (
            "modules.py",
            ["gnome/__init__.py", "gnome/base.py", "gnome/core.py", "gnome/page.html",
             "gnome/reader.py", "gnome/schema_user.py", "schemas/thing.schema.json"],
        ),
        (
            "nested.py",
            ["gnome/__init__.py", "gnome/base.py", "gnome/core.py", "gnome/deep/__init__.py",
             "gnome/deep/leaf.py", "gnome/nested.py"],
        ),
        ("dynamic.py", ["gnome/__init__.py", "gnome/base.py", "gnome/core.py", "gnome/dynamic.py"]),
        # A markdown cell is not code; magics and shell lines are left out.
        (
            "audit.ipynb",
            ["gnome/__init__.py", "gnome/base.py", "gnome/core.py", "gnome/deep/__init__.py",
             "gnome/deep/leaf.py", "gnome/lazy.py"],
        ),
        # Nothing of the package; a relative import in a script is not the package's.
        ("nothing.py", []),
    ],
)
def test_the_walk_finds_every_kind_of_import(tmp_path, script, expected):
    package = write_package(tmp_path)
    found = reached_files(tmp_path / "scripts" / script, package, data_folders=[tmp_path / "schemas"])
    assert names(found, tmp_path) == expected


def test_the_walk_follows_a_changed_import(tmp_path):
    package = write_package(tmp_path)
    script = tmp_path / "scripts" / "attribute.py"
    assert "gnome/unused.py" not in names(reached_files(script, package), tmp_path)
    (package / "base.py").write_text("VALUE = 1\n\ndef later():\n    import gnome.unused\n")
    assert "gnome/unused.py" in names(reached_files(script, package), tmp_path)


def test_an_import_of_a_module_the_package_lacks_names_the_file_and_line(tmp_path):
    package = write_package(tmp_path)
    (tmp_path / "scripts/typo.py").write_text("import os\nfrom gnome.plots import draw\n")
    message = r"typo\.py, line 2: imports gnome\.plots, but the package has no module gnome\.plots \(no .*gnome/plots\.py or "
    with pytest.raises(ImportWalkError, match=message + r"package folder\)"):
        reached_files(tmp_path / "scripts/typo.py", package)
    (package / "base.py").write_text("from .missing import x\n")
    message = r"base\.py, line 1: imports gnome\.missing, but the package has no module gnome\.missing"
    with pytest.raises(ImportWalkError, match=message):
        reached_files(tmp_path / "scripts/attribute.py", package)


def test_a_file_that_cannot_be_walked_is_named(tmp_path):
    package = write_package(tmp_path)
    (tmp_path / "scripts/broken.py").write_text("from gnome import (\n")
    with pytest.raises(ImportWalkError, match=r"broken\.py, line 1: not valid Python, so its imports cannot be found"):
        reached_files(tmp_path / "scripts/broken.py", package)
    (tmp_path / "scripts/bad.ipynb").write_text("[]")
    message = r"bad\.ipynb: not a Jupyter notebook \(expected JSON with a 'cells' list\)"
    with pytest.raises(ImportWalkError, match=message):
        reached_files(tmp_path / "scripts/bad.ipynb", package)
    with pytest.raises(ImportWalkError, match=r"absent\.py: cannot be read to find its imports"):
        reached_files(tmp_path / "scripts/absent.py", package)
    (package / "deep/leaf.py").write_text("from ...outside import x\n")
    with pytest.raises(ImportWalkError, match=r"leaf\.py, line 1: relative import beyond the top of the package"):
        reached_files(tmp_path / "scripts/lazy.py", package)


def test_input_paths_are_relative_inside_the_working_directory_and_absolute_outside(tmp_path):
    (tmp_path / "code/workflow").mkdir(parents=True)
    (tmp_path / "project").mkdir()
    module = tmp_path / "code/workflow/model.py"
    assert input_path(module, tmp_path / "code") == "workflow/model.py"
    assert input_path(module, tmp_path / "project") == str(module.resolve())


# ------------------------------------------------------------- the workflow's own scripts
def test_every_rule_takes_its_library_inputs_from_the_script_it_runs():
    sources = rule_sources(RULES)
    assert len(sources) > 20
    for rule, (library, script) in sources.items():
        assert library == script, f"rule {rule}: library({library!r}) but its script is {script!r}"


def test_the_walk_finds_what_the_issue_found_missing():
    scripts = RULES.parent / "scripts"

    def files(script):
        return set(names(reached(scripts / script), REPO / "workflow"))

    assert "gnome/measures.py" in files("evaluate_models.py")
    assert {"gnome/io.py", "gnome/formats/c3d.py", "gnome/formats/_common.py"} <= files("clean_recordings.py")
    assert "gnome/explorer_template.html" in files("build_explorer.py")
    assert "schemas/config.schema.yaml" in files("check_session.py")
    assert "gnome/explorer_template.html" not in files("plot_availability.py")
    for plot in scripts.glob("plot_*.py"):
        assert "gnome/files.py" in files(plot.name), plot.name
    assert "gnome/audit.py" in set(names(reached(REPO / "workflow/notebooks/audit.py.ipynb"), REPO / "workflow"))


# Each script's imports run in a fresh set of modules: what Python loads is a lower bound of
# what the walk must find (the walk also follows imports inside functions).
LOADED = r"""
import ast, json, sys
from pathlib import Path
found = {}
for path in sys.argv[1:]:
    if path.endswith(".ipynb"):
        cells = json.loads(Path(path).read_text())["cells"]
        text = "\n".join(
            line for cell in cells if cell["cell_type"] == "code"
            for line in "".join(cell["source"]).splitlines() if not line.lstrip().startswith(("%", "!"))
        )
    else:
        text = Path(path).read_text()
    for name in [name for name in sys.modules if name == "gnome" or name.startswith("gnome.")]:
        del sys.modules[name]
    tree = ast.parse(text)
    imports = [node for node in tree.body if isinstance(node, (ast.Import, ast.ImportFrom))]
    exec(compile(ast.Module(body=imports, type_ignores=[]), path, "exec"), {})
    found[path] = sorted(
        module.__file__ for name, module in sys.modules.items()
        if (name == "gnome" or name.startswith("gnome.")) and getattr(module, "__file__", None)
    )
print(json.dumps(found))
"""


@pytest.mark.slow
def test_the_walk_finds_every_module_the_scripts_load():
    sources = [*sorted((RULES.parent / "scripts").glob("*.py")), RULES.parent / "notebooks/audit.py.ipynb"]
    done = subprocess.run(
        [sys.executable, "-c", LOADED, *map(str, sources)], capture_output=True, text=True, cwd=REPO,
        env={**os.environ, "MPLBACKEND": "Agg"},
    )
    assert done.returncode == 0, done.stderr[-3000:]
    loaded = json.loads(done.stdout)
    assert len(loaded) == len(sources)
    for source, modules in loaded.items():
        modules = {Path(module).resolve() for module in modules}
        assert PACKAGE.resolve() / "__init__.py" in modules, source
        missing = modules - set(reached(source))
        assert not missing, f"{source}: the walk misses {sorted(map(str, missing))}"


# ------------------------------------------------------------------ a small finished run
def parse_plan(text):
    """A dry run's jobs, as Snakemake prints them: (rule, inputs, outputs, reason) for each.

    A job's log files count among its outputs: another rule may read one (render_audit reads
    the notebook that audit_study executed, which Snakemake keeps as that job's log)."""
    jobs = []
    for block in re.split(r"^(?:local)?(?:rule|checkpoint) ", text, flags=re.M)[1:]:
        rule = block.split(":", 1)[0].strip()
        fields = {}
        for field in ("input", "output", "log", "reason"):
            found = re.search(rf"^\s+{field}: (.*)$", block, re.M)
            fields[field] = found.group(1) if found else ""
        jobs.append(
            (
                rule,
                [name.strip() for name in fields["input"].split(",") if name.strip()],
                [name.strip() for name in f"{fields['output']},{fields['log']}".split(",") if name.strip()],
                fields["reason"],
            )
        )
    return jobs


def planned_jobs(directory, checkout=None, *targets):
    """The dry run's jobs: (rule, its input files, the reason it is planned) for each."""
    plan = snakemake(directory, "--dry-run", *targets, checkout=checkout)
    assert plan.returncode == 0, plan.stderr[-3000:]
    text = plan.stdout + plan.stderr
    return [(rule, inputs, reason) for rule, inputs, _, reason in parse_plan(text)], text


@pytest.fixture(scope="module")
def study(checkout_with_run):
    """The small session run inside a copy of the checkout, as the README's command runs it."""
    return checkout_with_run


def forced_plan(study, *args):
    """Every job a forced dry run plans (rule, inputs, outputs, reason), how many jobs each rule
    has, and the rule graph (rule -> the rules that read its outputs)."""
    forced = snakemake(study, "--dry-run", "--forceall", *args)
    assert forced.returncode == 0, forced.stderr[-3000:]
    jobs = parse_plan(forced.stdout + forced.stderr)
    counts = {}
    for rule, _, _, _ in jobs:
        counts[rule] = counts.get(rule, 0) + 1
    made_by = {output: rule for rule, _, outputs, _ in jobs for output in outputs}
    users = {rule: set() for rule in counts}
    for rule, inputs, _, _ in jobs:
        for name in inputs:
            if name in made_by:
                users[made_by[name]].add(rule)
    return counts, users, jobs


@pytest.fixture(scope="module")
def dag(study):
    """The finished run's jobs as a forced dry run plans them (forced_plan)."""
    counts, users, jobs = forced_plan(study)
    assert counts.get("fit_model") == 2, jobs[-10:]
    return counts, users, jobs


@pytest.fixture(scope="module")
def simulated_dag(study):
    """The jobs of the same study on the simulated corpus (checkout_run.SIMULATED), planned by force."""
    counts, users, jobs = forced_plan(study, "--configfile", SIMULATED_FILE)
    assert counts.get("simulate_corpus") == 1 and counts.get("fit_model") == 2, sorted(counts)
    return counts, users, jobs


def reaching_in(study, counts):
    """rule -> the library files (relative to the checkout) its script reaches, by the walk, for
    the rules of ``counts``."""
    found = {}
    for rule, (_, script) in rule_sources(study / "workflow" / "rules").items():
        if rule in counts and script:
            files = reached(study / "workflow/rules" / script, study / "workflow/gnome", study / "workflow/schemas")
            found[rule] = {Path(path).resolve().relative_to(study.resolve()).as_posix() for path in files}
    return found


@pytest.fixture(scope="module")
def reaching(study, dag):
    """rule -> the library files its script reaches, for the rules of the finished run."""
    return reaching_in(study, dag[0])


def downstream(rules, users):
    found, queue = set(), list(rules)
    while queue:
        for user in users.get(queue.pop(), ()):
            if user not in found:
                found.add(user)
                queue.append(user)
    return found


@pytest.mark.slow
def test_a_finished_run_has_nothing_to_do(study):
    jobs, text = planned_jobs(study)
    assert not jobs and "Nothing to be done" in text, text[-3000:]


@pytest.mark.slow
@pytest.mark.parametrize("changed", library_files())
def test_every_job_of_the_rules_that_reach_a_library_file_has_it_as_input(study, dag, simulated_dag, changed):
    # One forced plan shows every job's inputs; the dry runs below prove that a changed input
    # plans its jobs, so here it is enough that the file is an input of exactly the right jobs.
    # The session's plan, then the simulated corpus's (which adds simulate_corpus).
    for counts, _, jobs in (dag, simulated_dag):
        readers = {rule for rule, files in reaching_in(study, counts).items() if changed in files}
        listed = {}
        for rule, inputs, _, _ in jobs:
            if changed in inputs:
                listed[rule] = listed.get(rule, 0) + 1
        assert set(listed) == readers, (changed, sorted(listed), sorted(readers))
        for rule in readers:
            assert listed[rule] == counts[rule], (changed, rule, listed[rule], counts[rule])


def changed_in_turn(study, reaching, role):
    """The library file of the given role: reached by the most rules, by the fewest (at least
    one), or by none."""
    counts = {name: sum(name in files for files in reaching.values()) for name in library_files()}
    if role == "most":
        return max(sorted(counts), key=lambda name: counts[name])
    if role == "fewest":
        return min(sorted(name for name in counts if counts[name]), key=lambda name: counts[name])
    unreached = sorted(name for name in counts if not counts[name])
    if not unreached:
        pytest.skip("every library file is reached by some rule's script")
    return unreached[0]


@pytest.mark.slow
@pytest.mark.parametrize("role", ["most", "fewest", "none"])
def test_a_changed_library_file_plans_exactly_the_rules_that_reach_it(study, dag, reaching, role):
    counts, users, _ = dag
    changed = changed_in_turn(study, reaching, role)
    readers = {rule for rule, files in reaching.items() if changed in files}
    target = study / changed
    text, times = target.read_bytes(), target.stat()
    comment = {".html": b"<!-- changed -->\n", ".json": b"\n"}.get(target.suffix, b"# changed\n")
    try:
        target.write_bytes(text + comment)
        # Newer than every output, whatever the file system's time resolution.
        newest = max(path.stat().st_mtime for path in (study / "results").rglob("*") if path.is_file())
        os.utime(target, (newest + 5, newest + 5))
        jobs, plan = planned_jobs(study)
    finally:
        target.write_bytes(text)
        os.utime(target, ns=(times.st_atime_ns, times.st_mtime_ns))
    planned = [rule for rule, _, _ in jobs]
    # The jobs that read the file are every job of the rules whose script reaches it.
    assert {rule for rule, inputs, _ in jobs if changed in inputs} == readers, plan[-4000:]
    for rule in readers:
        assert planned.count(rule) == counts[rule], (rule, plan[-4000:])
    # After them only what uses their outputs, planned for that reason alone.
    assert set(planned) - {"all"} == readers | (downstream(readers, users) - {"all"}), plan[-4000:]
    for rule, inputs, reason in jobs:
        if changed not in inputs:
            assert re.fullmatch(r"Input files updated by another job: [^;]*", reason), (rule, reason)
    if readers:
        assert any(f"Updated input files: {changed}" in reason for _, _, reason in jobs), plan[-3000:]
    else:
        assert "Nothing to be done" in plan, plan[-3000:]


@pytest.mark.slow
def test_the_whole_checkout_copied_elsewhere_plans_nothing(study, tmp_path):
    moved = copy_run(study, tmp_path / "elsewhere" / "copy-of-checkout")
    jobs, text = planned_jobs(moved)
    assert not jobs and "Nothing to be done" in text, text[-3000:]


# The outputs a project folder outside the checkout is run for: a figure, an explorer page and
# the suggested guides, which reach the library through several scripts (the whole study would
# show the same for more jobs).
PROJECT_TARGETS = ("results/figures/availability.png", "results/explorer/plain-linear.html", "results/guides/suggested.csv")


@pytest.mark.slow
def test_a_project_folder_outside_the_checkout_copied_to_a_sibling_plans_nothing(study, reaching, tmp_path):
    project = tmp_path / "projects" / "session"
    project.mkdir(parents=True)
    for name in PROJECT_FILES:
        (shutil.copytree if (study / name).is_dir() else shutil.copy2)(study / name, project / name)
    done = snakemake(project, *PROJECT_TARGETS, checkout=study)
    assert done.returncode == 0, done.stderr[-5000:]
    # The library inputs name the checkout's files where they are, so a copy names the same.
    jobs, text = planned_jobs(project, study, *PROJECT_TARGETS)
    assert not jobs and "Nothing to be done" in text, text[-3000:]
    sibling = copy_run(project, tmp_path / "projects" / "session-copy")
    jobs, text = planned_jobs(sibling, study, *PROJECT_TARGETS)
    assert not jobs and "Nothing to be done" in text, text[-3000:]
    # And a change to the code still reaches the copy's rules: a file the figure's script
    # reaches and the fit's does not.
    changed = min(reaching["plot_availability"] - reaching["fit_model"])
    expected = {rule for rule, files in reaching.items() if changed in files}
    library = study / changed
    text, times = library.read_bytes(), library.stat()
    try:
        library.write_bytes(text + {".html": b"<!-- changed -->\n"}.get(library.suffix, b"# changed\n"))
        newest = max(path.stat().st_mtime for path in (sibling / "results").rglob("*") if path.is_file())
        os.utime(library, (newest + 5, newest + 5))
        jobs, plan = planned_jobs(sibling, study, *PROJECT_TARGETS)
    finally:
        library.write_bytes(text)
        os.utime(library, ns=(times.st_atime_ns, times.st_mtime_ns))
    readers = {rule for rule, inputs, _ in jobs if str(library.resolve()) in inputs}
    assert "plot_availability" in readers and readers <= expected, plan[-3000:]
    assert readers == expected & {rule for rule, _, _ in jobs}, plan[-3000:]
    # Nothing upstream of the figure that does not reach the file reruns.
    assert not ({"fit_model", "clean_recordings"} - expected) & {rule for rule, _, _ in jobs}, plan[-3000:]
