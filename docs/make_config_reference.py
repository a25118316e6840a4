"""Write docs/config-reference.md, a table per config section, from the schema's descriptions.

Run after editing workflow/schemas/config.schema.yaml:

    .venv/bin/python docs/make_config_reference.py

(tests/unit/test_config.py fails while the page is out of date).
"""

from pathlib import Path

from gnome.config import load_schema
from gnome.files import write_text

PAGE = Path(__file__).resolve().parent / "config-reference.md"

HEADER = """# Configuration reference

Generated from `workflow/schemas/config.schema.yaml` by `docs/make_config_reference.py`; do not
edit by hand. How the configuration works (defaults, derived keys, messages) is in
[configuration.md](configuration.md).

Every key is optional. A key left out takes its default, or, where the default column says
*derived*, a value worked out from the rest of the config; the run lists what it derived.
"""


def _value(value):
    """A default as YAML flow style would write it."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, list):
        return "[" + ", ".join(_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k}: {_value(v)}" for k, v in value.items()) + "}"
    return str(value)


def _type(node):
    if "enum" in node:
        return " \\| ".join(f"`{_value(v)}`" for v in node["enum"])
    types = node.get("type", "")
    types = [types] if isinstance(types, str) else list(types)
    if "array" in types and isinstance(node.get("items"), dict):
        inner = node["items"].get("type") or ("choice" if "enum" in node["items"] else "")
        types = [f"list of {inner}s" if t == "array" and inner else t for t in types]
    return " or ".join(types)


def _text(text):
    return " ".join(str(text).split()).replace("|", "\\|")


def _default(node, required):
    if "x-derived" in node:
        return f"*derived*: {_text(node['x-derived'])}"
    if "default" in node:
        return f"`{_text(_value(node['default']))}`"
    return "(required)" if required else ""


def _table(node):
    required = set(node.get("required", []))
    rows = ["| key | type | default | description |", "| --- | --- | --- | --- |"]
    for key, sub in node["properties"].items():
        rows.append(f"| `{key}` | {_type(sub)} | {_default(sub, key in required)} | {_text(sub.get('description', ''))} |")
    return "\n".join(rows) + "\n"


def _sections(node, name, depth):
    """(title, description, table) of ``node`` and of every object within it that has keys."""
    found = []
    if "properties" in node:
        found.append((name, node.get("description", ""), _table(node)))
        for key, sub in node["properties"].items():
            found += _sections(sub, f"{name}.{key}" if name else key, depth + 1)
    extra = node.get("additionalProperties")
    if isinstance(extra, dict):
        found += _sections(extra, f"{name}.<name>", depth + 1)
    items = node.get("items")
    if isinstance(items, dict):
        found += _sections(items, f"{name}[]", depth + 1)
    return found


def render(schema):
    """The reference page for a schema, as Markdown."""
    parts = [HEADER]
    for title, description, table in _sections(schema, "", 0):
        heading = "Top-level keys" if not title else f"`{title}`"
        parts.append(f"## {heading}\n\n{_text(description)}\n\n{table}" if title else f"## {heading}\n\n{table}")
    return "\n".join(parts)


if __name__ == "__main__":
    write_text(render(load_schema()), PAGE)
    print(f"wrote {PAGE}")
