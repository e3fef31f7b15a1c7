"""Parsing a user's JSON file (``calib.json``, ``marker.json``) into plain values, or one
:class:`~vass_base.errors.InputError` line.

Python's :func:`json.loads` accepts what a user's file must not hold here and fails in ways the
command line would show as a traceback: ``NaN`` and ``Infinity`` (not JSON, but Python writes
and reads them), a number such as ``1e400`` that silently becomes infinity, and nesting deep
enough to exhaust the interpreter's recursion limit (``RecursionError``).
"""

from __future__ import annotations

import json
import math
from typing import Any

from vass_base.errors import InputError


def parse_json(text: str, source: str) -> Any:
    """The value of a JSON document, every number in it finite.

    Parameters
    ----------
    text
        The file's text.
    source
        What the file is, for messages (e.g. ``"marker file 'm.json'"``).

    Raises
    ------
    InputError
        Not valid JSON, ``NaN``/``Infinity``, a number beyond the range of a float, or nested
        too deep to read.
    """
    def constant(name: str) -> float:
        raise InputError(f"{source} holds {name}, which is not a number JSON allows; write the "
                         "value (or null where there is none)")

    def number(token: str) -> float:
        value = float(token)
        if not math.isfinite(value):
            raise InputError(f"{source} holds the number {token[:30]}, beyond the range of a "
                             "float; write the value in the file's units (m, s, px)")
        return value

    def integer(token: str) -> int | float:
        # a whole number of more digits than any count or size here: as a float (refused
        # beyond the float range), never Python's unbounded int (whose parse of thousands of
        # digits raises ValueError)
        return int(token) if len(token) <= 18 else number(token)

    try:
        return json.loads(text, parse_constant=constant, parse_float=number,
                          parse_int=integer)
    except json.JSONDecodeError as exc:
        raise InputError(f"{source} is not valid JSON (line {exc.lineno}: {exc.msg})") from None
    except RecursionError:
        raise InputError(f"{source} is nested too deep to read (thousands of brackets); it is "
                         "not a file vass wrote: write it again") from None


def is_number(value: Any) -> bool:
    """Whether ``value`` is a JSON number (int or float; ``true``/``false`` are not)."""
    return isinstance(value, (int, float)) and not isinstance(value, bool)
