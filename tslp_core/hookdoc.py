"""The hook reference (``docs/hooks.md``), generated from the hook specs' own docstrings.

``python -m tslp_core.hookdoc`` prints it and ``python -m tslp_core.hookdoc --write`` rewrites the
file; a test fails when the file and the specs disagree, so the reference cannot go stale.
"""

from __future__ import annotations

import inspect
import re
import sys
from pathlib import Path

from tslp_core import hookspecs

REFERENCE = Path(__file__).resolve().parents[1] / "docs" / "hooks.md"
REGENERATE = "python -m tslp_core.hookdoc --write"

_ROLE = re.compile(r":(?:class|func|meth|attr|mod|data):`~?([\w.]+)`")
_FIELD = re.compile(r"^:(param (\w+)|return):\s*(.*)$")


def hook_groups() -> list[tuple[str, list[str]]]:
    """(title, hook names) in the order of ``hookspecs``: each banner comment opens a group."""
    groups: list[tuple[str, list[str]]] = []
    lines = inspect.getsource(hookspecs).splitlines()
    for i, line in enumerate(lines):
        if line.startswith("# ") and i and lines[i - 1].startswith("# ---"):
            banner = []
            for text in lines[i:]:
                if text.startswith("# ---"):
                    break
                banner.append(text[2:].strip())
            groups.append((" ".join(banner), []))
        match = re.match(r"def (tslp_\w+)\(", line)
        if match and groups:
            groups[-1][1].append(match.group(1))
    return groups


def _plain(text: str) -> str:
    """Sphinx roles as code spans: ``:class:`~tslp_core.specs.PolicySpec``` -> ```PolicySpec```."""
    return _ROLE.sub(lambda m: f"`{m.group(1).rsplit('.', 1)[-1]}`", text).replace("``", "`")


def _hook_section(name: str) -> str:
    function = getattr(hookspecs, name)
    signature = str(inspect.signature(function)).replace("'", "")
    prose: list[str] = []
    fields: list[list[str]] = []
    for line in inspect.getdoc(function).splitlines():
        match = _FIELD.match(line.strip())
        if match:
            label = f"`{match.group(2)}`" if match.group(2) else "returns"
            fields.append([f"- {label}: {match.group(3)}"])
        elif fields and line.strip():
            fields[-1].append(line.strip())
        elif not fields:
            prose.append(line)
    parts = [f"### `{name}{signature}`", "", _plain("\n".join(prose).strip())]
    if fields:
        parts += ["", *(_plain(" ".join(field)) for field in fields)]
    return "\n".join(parts)


def render() -> str:
    """The whole reference as Markdown."""
    sections = [
        "# Hook reference",
        "",
        f"Generated from `tslp_core/hookspecs.py` by `{REGENERATE}`; do not edit by hand.",
        "CONTRIBUTING.md shows a plugin; `tslp plugins --hooks` shows which installed plugin implements which hook.",
        "",
        _plain(inspect.getdoc(hookspecs)),
    ]
    for title, names in hook_groups():
        sections += ["", f"## {_plain(title).rstrip('.')}", ""]
        sections += [_hook_section(name) + "\n" for name in names]
    return "\n".join(sections).rstrip() + "\n"


def main(argv: list[str]) -> int:
    if argv == ["--write"]:
        REFERENCE.write_text(render())
        print(f"wrote {REFERENCE}")
        return 0
    if argv:
        print(f"usage: python -m tslp_core.hookdoc [--write]; got {' '.join(argv)}", file=sys.stderr)
        return 2
    sys.stdout.write(render())
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
