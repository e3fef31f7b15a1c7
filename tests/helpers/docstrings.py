"""The names a numpy-style docstring documents in its ``Parameters`` (and ``Attributes``)
section.

A small reader of the numpydoc layout, enough for the API checks: the section starts at a line
``Parameters`` underlined with dashes and ends at the next underlined heading or the end; an
entry is a line at the section's own indentation, ``name``, ``name : type`` or ``a, b`` (several
names described together).
"""

from __future__ import annotations

import inspect
import re

_HEADING = re.compile(r"^\s*-{3,}\s*$")


def documented_parameters(obj: object, section: str = "Parameters") -> list[str]:
    """Names in the ``section`` of ``obj``'s docstring, in order (``*args`` and ``**options``
    keep their stars)."""
    doc = inspect.getdoc(obj) or ""
    lines = doc.splitlines()
    try:
        start = next(i for i in range(len(lines) - 1)
                     if lines[i].strip() == section and _HEADING.match(lines[i + 1]))
    except StopIteration:
        return []
    names: list[str] = []
    body = lines[start + 2:]
    indent = None
    for k, line in enumerate(body):
        if k + 1 < len(body) and _HEADING.match(body[k + 1]):
            break  # the next section's heading
        if not line.strip():
            continue
        depth = len(line) - len(line.lstrip())
        if indent is None:
            indent = depth
        if depth != indent:
            continue  # an entry's description
        head = line.strip().split(" : ")[0]
        names += [name.strip() for name in head.split(",") if name.strip()]
    return names


def signature_parameters(obj: object) -> list[str]:
    """Parameter names of ``obj``'s signature, ``*args``/``**kwargs`` with their stars, without
    ``self`` and ``cls``."""
    out = []
    for p in inspect.signature(obj).parameters.values():
        if p.name in ("self", "cls"):
            continue
        star = {inspect.Parameter.VAR_POSITIONAL: "*", inspect.Parameter.VAR_KEYWORD: "**"}
        out.append(star.get(p.kind, "") + p.name)
    return out


def documented_fields(obj: object) -> set[str]:
    """Names a class's docstring documents in its Parameters and Attributes sections."""
    return set(documented_parameters(obj)) | set(documented_parameters(obj, "Attributes"))
