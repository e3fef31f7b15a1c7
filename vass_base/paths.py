"""Refuse, before any work, a command whose outputs would overwrite its inputs or each other.

Atomic writes keep a file whole, but they happily replace a user's grid photo with a diagnostic
figure when both have the same name.  :func:`check_outputs` compares the real paths (symbolic
links and ``..`` resolved, hard links by inode) of every input and output a command names.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Mapping
from pathlib import Path

from vass_base.errors import InputError

PathLike = str | os.PathLike[str]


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
