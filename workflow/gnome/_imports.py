"""The files of a package that a script reaches through its imports, found without running it.

Snakemake reruns a rule when its script changes, not when a module the script imports does.
The workflow therefore makes every file of ``gnome`` that a rule's script (or notebook) can
execute an input of that rule, computed here when the workflow is parsed:

- every import statement counts, at module level or inside a function, class, ``try`` or
  ``if`` (a function-level import runs when the function does); relative imports resolve
  against the importing module; ``importlib.import_module("gnome.x")`` with a literal name
  counts too;
- importing ``gnome.a.b`` runs ``gnome/__init__.py`` and ``gnome/a/__init__.py`` first, so they
  count; ``from gnome.a import b`` counts ``gnome/a/b.py`` when ``b`` is a module;
- a file that is not Python (``explorer_template.html``, a schema) counts when a module that is
  reached names it in a string literal (its file name, or its path below the folder searched).

The walk is transitive: the result is closed under imports. It is workflow tooling, not part of
the library's science, and imports nothing else of the package, so that no rule reaches it.
"""

from __future__ import annotations

import ast
import json
import os
from functools import lru_cache
from pathlib import Path

__all__ = ["ImportWalkError", "reached_files", "input_path"]


class ImportWalkError(ValueError):
    """A script or module imports a module of the package that does not exist, or cannot be read."""


def reached_files(source, package_dir, *, data_folders=()):
    """Every file of the package that ``source`` reaches through its imports, sorted.

    Parameters
    ----------
    source : path-like
        A Python script (``.py``) or a Jupyter notebook (``.ipynb``, its code cells) outside
        or inside the package.
    package_dir : path-like
        The package's folder (the one holding its ``__init__.py``); its name is the name the
        imports use (``gnome``).
    data_folders : sequence of path-like
        Folders besides the package's own whose files count when a reached module names them.

    Returns
    -------
    list of Path
        Absolute paths: the modules (``__init__.py`` of each package on the way included) and
        the data files they name. Empty when ``source`` imports nothing of the package.

    Raises
    ------
    ImportWalkError
        ``source`` or a module it reaches imports ``gnome.x`` where the package has no module
        ``x``, or a file cannot be read or parsed.
    """
    package_dir = Path(package_dir).resolve()
    source = Path(source).resolve()
    package = package_dir.name
    modules = set()
    queue = [(source, _module_name(source, package_dir))]
    seen = {source}
    while queue:
        path, name = queue.pop()
        for imported in _imports(path, name, package, package_dir):
            file = _module_file(imported, package_dir)
            if file not in seen:
                seen.add(file)
                modules.add(file)
                queue.append((file, imported))
    if source in modules:
        modules.discard(source)
    data = _data_files(package_dir, tuple(Path(folder).resolve() for folder in data_folders))
    named = set()
    for module in modules:
        literals = _literals(module)
        named.update(file for key, file in data if key in literals)
    return sorted(modules | named)


def input_path(path, workdir):
    """How a rule input names ``path``: relative to ``workdir`` when the file lies inside it
    (a project folder copied or moved with the code inside it names the same files), absolute
    otherwise (a project folder outside the code names the code where it stays)."""
    path = Path(path).resolve()
    workdir = Path(workdir).resolve()
    if path.is_relative_to(workdir):
        return path.relative_to(workdir).as_posix()
    return str(path)


# ----------------------------------------------------------------------------- parsing
def _module_name(path, package_dir):
    """The dotted name of a file inside the package, or None for a file outside it."""
    if not path.is_relative_to(package_dir):
        return None
    parts = [package_dir.name, *path.relative_to(package_dir).with_suffix("").parts]
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _version(path):
    """What tells one version of a file from another, so that each is parsed once: the
    workflow asks for the same modules rule after rule."""
    try:
        stat = path.stat()
    except OSError as error:
        raise ImportWalkError(f"{path}: cannot be read to find its imports ({error.strerror})") from None
    return stat.st_mtime_ns, stat.st_size


def _tree(path):
    return _parse(path, _version(path))


@lru_cache(maxsize=None)
def _parse(path, version):
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as error:
        raise ImportWalkError(f"{path}: cannot be read to find its imports ({error.strerror})") from None
    if path.suffix == ".ipynb":
        text = _notebook_code(path, text)
    try:
        return ast.parse(text, filename=str(path))
    except SyntaxError as error:
        raise ImportWalkError(
            f"{path}, line {error.lineno}: not valid Python, so its imports cannot be found ({error.msg})"
        ) from None


def _notebook_code(path, text):
    """The code cells of a notebook as one Python text; IPython magics and shell lines left out."""
    try:
        cells = json.loads(text)["cells"]
    except (ValueError, KeyError, TypeError):
        raise ImportWalkError(f"{path}: not a Jupyter notebook (expected JSON with a 'cells' list)") from None
    lines = []
    for cell in cells:
        if cell.get("cell_type") != "code":
            continue
        source = cell.get("source", "")
        source = "".join(source) if isinstance(source, list) else source
        lines += ["" if line.lstrip().startswith(("%", "!")) else line for line in source.splitlines()]
    return "\n".join(lines) + "\n"


def _imports(path, name, package, package_dir):
    """Dotted names of the package's modules that ``path`` (module ``name``, or None) imports."""
    return _imports_of(path, _version(path), name, package, package_dir)


@lru_cache(maxsize=None)
def _imports_of(path, version, name, package, package_dir):
    is_package = path.name == "__init__.py"
    found = []
    for node in ast.walk(_tree(path)):
        if isinstance(node, ast.Import):
            for alias in node.names:
                found += _with_parents(alias.name, package, path, node, package_dir)
        elif isinstance(node, ast.ImportFrom):
            base = _absolute(node, name, is_package, path)
            if base is None:
                continue
            found += _with_parents(base, package, path, node, package_dir)
            if base.split(".")[0] != package:
                continue
            for alias in node.names:
                child = f"{base}.{alias.name}"
                if alias.name != "*" and _exists(child, package_dir):
                    found.append(child)
        elif (
            isinstance(node, ast.Call)
            and _is_import_module(node.func)
            and node.args
            and isinstance(node.args[0], ast.Constant)
            and isinstance(node.args[0].value, str)
        ):
            found += _with_parents(node.args[0].value, package, path, node, package_dir)
    return tuple(found)


def _is_import_module(func):
    return (isinstance(func, ast.Attribute) and func.attr == "import_module") or (
        isinstance(func, ast.Name) and func.id == "import_module"
    )


def _absolute(node, name, is_package, path):
    """The absolute module name of a ``from ... import`` (None for a relative one outside a package)."""
    if node.level == 0:
        return node.module
    if name is None:
        return None
    parts = name.split(".") if is_package else name.split(".")[:-1]
    if node.level - 1 >= len(parts):
        raise ImportWalkError(f"{path}, line {node.lineno}: relative import beyond the top of the package")
    parts = parts[: len(parts) - (node.level - 1)]
    return ".".join([*parts, node.module] if node.module else parts)


def _with_parents(dotted, package, path, node, package_dir):
    """``gnome.a.b`` and the packages that importing it runs first: gnome, gnome.a."""
    parts = dotted.split(".")
    if parts[0] != package:
        return []
    names = [".".join(parts[: k + 1]) for k in range(len(parts))]
    for module in names:
        if not _exists(module, package_dir):
            relative = module.split(".")[1:]
            raise ImportWalkError(
                f"{path}, line {node.lineno}: imports {dotted}, but the package has no module "
                f"{module} (no {package_dir.joinpath(*relative)}.py or package folder)"
            )
    return names


def _exists(dotted, package_dir):
    try:
        _module_file(dotted, package_dir)
    except FileNotFoundError:
        return False
    return True


def _module_file(dotted, package_dir):
    folder = package_dir.joinpath(*dotted.split(".")[1:])
    if (folder / "__init__.py").is_file():
        return folder / "__init__.py"
    if folder.with_suffix(".py").is_file() and folder != package_dir:
        return folder.with_suffix(".py")
    raise FileNotFoundError(dotted)


# -------------------------------------------------------------------------- data files
def _data_files(package_dir, data_folders):
    """(name, path) pairs a literal can name: each file's name and its path below its folder."""
    pairs = []
    for root in (package_dir, *data_folders):
        if not root.is_dir():
            continue
        for dirpath, dirnames, filenames in os.walk(root):
            dirnames[:] = sorted(d for d in dirnames if d != "__pycache__" and not d.endswith(".egg-info"))
            for filename in sorted(filenames):
                if filename.endswith((".py", ".pyc")):
                    continue
                file = Path(dirpath) / filename
                pairs.append((filename, file))
                pairs.append((file.relative_to(root).as_posix(), file))
    return pairs


def _literals(path):
    return _literals_of(path, _version(path))


@lru_cache(maxsize=None)
def _literals_of(path, version):
    return {
        node.value for node in ast.walk(_tree(path)) if isinstance(node, ast.Constant) and isinstance(node.value, str)
    }
