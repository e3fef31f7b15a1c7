"""Refuse, before any work, a command whose outputs would overwrite its inputs or each other,
or land outside the folder the user named.

Atomic writes keep a file whole, but they happily replace a user's grid photo with a diagnostic
figure when both have the same name.  :func:`check_outputs` compares the real paths (symbolic
links and ``..`` resolved, hard links by inode) of every input and output a command names.

Names that become paths (a robot's in ``marker.json``, a run's in a campaign, ``NAME=`` in
``vass align TRACK NAME=LOG``) all keep one rule, :func:`check_name` (docs/design.md: ASCII
letters, digits, ``-``, ``_`` and ``.``, not first); :func:`check_inside` proves that an output
built from such a name, symbolic links resolved, stays inside its folder.
"""

from __future__ import annotations

import os
import re
from collections.abc import Iterable, Mapping
from pathlib import Path

from vass_base.errors import InputError

PathLike = str | os.PathLike[str]

#: The characters of a name that becomes a path: ASCII letters, digits, ``-``, ``_`` and ``.``,
#: neither ``.`` nor ``-`` first (no hidden file, no ``.`` or ``..``, no name a shell tool reads
#: as an option).  No separator, no space, no control or shell character, no Unicode
#: look-alike: the same name on every file system and in a shell.
NAME_PATTERN = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.-]*")
#: Longest such name (characters): a robot's name goes into ``STEM.NAME.tum`` and a run's into
#: ``.NAME.partial-PID-XXXXXXXX``, which must stay below the 255 bytes of a file name.
MAX_NAME_LENGTH = 64
NAME_RULE = (f"ASCII letters, digits, '-', '_' and '.' ('.' and '-' not first), at most "
             f"{MAX_NAME_LENGTH} characters")


def name_problem(name: object) -> str | None:
    """What keeps ``name`` from becoming a file or folder name, or None when it keeps the rule
    (:data:`NAME_PATTERN`, at most :data:`MAX_NAME_LENGTH` characters).

    Parameters
    ----------
    name
        The name as given (anything: a JSON value, a CSV field).
    """
    if not isinstance(name, str):
        return "is not text"
    if not name:
        return "is empty"
    if len(name) > MAX_NAME_LENGTH:
        return f"is {len(name)} characters long"
    if NAME_PATTERN.fullmatch(name) is None:
        bad = next((c for c in name if not re.fullmatch(r"[A-Za-z0-9_.-]", c)), None)
        if bad is None:  # only the first character is wrong
            return f"starts with {name[0]!r}"
        return f"holds {_shown(bad)}"
    return None


def check_name(name: object, what: str) -> str:
    """``name`` itself, when it may become a file or folder name; else :class:`InputError`.

    Parameters
    ----------
    name
        The name as given.
    what
        What the name is, for the message (e.g. ``"robot name"``, ``"the log name"``).

    Raises
    ------
    InputError
        One line: the name (shortened and with control characters escaped), what is wrong and
        the rule.
    """
    problem = name_problem(name)
    if problem is not None:
        raise InputError(f"{what} {shown_name(name)} {problem}: a name that becomes a file or "
                         f"folder name must be {NAME_RULE}")
    return name  # type: ignore[return-value]


def shown_name(name: object, limit: int = 40) -> str:
    """``name`` for a one-line message: quoted, control characters escaped, shortened."""
    text = repr(name if not isinstance(name, str) or len(name) <= limit
                else name[:limit] + "...")
    return text


def _shown(char: str) -> str:
    if char == " ":
        return "a space"
    if char in "/\\":
        return f"the separator {char!r}"
    if not char.isprintable():
        return f"the control character U+{ord(char):04X}"
    return f"the character {char!r}" + ("" if char.isascii() else " (ASCII only)")


def check_inside(path: PathLike, folder: PathLike, what: str) -> Path:
    """``path`` resolved, when it lies inside ``folder`` (both resolved: ``..`` and symbolic
    links followed, a dangling link included); else :class:`InputError`.

    Parameters
    ----------
    path
        An output a command is about to write (existing or not).
    folder
        The folder the user named for it.
    what
        The output's role, for the message.

    Raises
    ------
    InputError
        When the resolved path is ``folder`` itself or outside it.
    """
    target = Path(os.path.abspath(path)).resolve()
    base = Path(os.path.abspath(folder)).resolve()
    if target == base or not target.is_relative_to(base):
        raise InputError(f"{what} {str(path)!r} would be written at {str(target)!r}, outside "
                         f"the folder {str(folder)!r} (a symbolic link or '..' in the way?); "
                         "remove the link or choose another output folder")
    return target


def same_file(a: PathLike, b: PathLike) -> bool:
    """Whether two paths name the same file (existing or not)."""
    pa, pb = Path(a), Path(b)
    if pa.exists() and pb.exists():
        try:
            return os.path.samefile(pa, pb)
        except OSError:
            pass
    return pa.resolve() == pb.resolve()


def check_outputs(inputs: Mapping[str, PathLike | None],
                  outputs: Mapping[str, PathLike | None]) -> None:
    """Raise :class:`InputError` if an output is one of the inputs or two outputs coincide.

    Parameters
    ----------
    inputs, outputs
        What each path is called in the message (e.g. ``"the grid image"``, ``"--plot"``) ->
        the path; None entries are skipped.  An input that is a folder also protects every file
        an output would put inside it only if that output is named here.

    Raises
    ------
    InputError
        Naming both roles and the path, and what to do.
    """
    named_in = [(role, path) for role, path in inputs.items() if path is not None]
    named_out = [(role, path) for role, path in outputs.items() if path is not None]
    for out_role, out_path in named_out:
        for in_role, in_path in named_in:
            if same_file(out_path, in_path):
                raise InputError(f"{out_role} {str(out_path)!r} is {in_role}: writing it would "
                                 "destroy an input; choose another output name")
    for i, (role_a, path_a) in enumerate(named_out):
        for role_b, path_b in named_out[i + 1:]:
            if same_file(path_a, path_b):
                raise InputError(f"{role_a} and {role_b} are both {str(path_a)!r}; give each "
                                 "output its own name")


def files_inside(folder: PathLike, names: Iterable[str]) -> dict[str, Path]:
    """The report files ``names`` a command would write in ``folder``, for
    :func:`check_outputs` (role: "the report's <name>")."""
    return {f"the report's {name}": Path(folder) / name for name in names}
