"""The one exception type that means "the user gave us something we cannot use".

Every package raises :class:`InputError` for bad input (a file that does not parse, a value out of
range, a path that cannot be written).  The command line turns it into one line on stderr and exit
status 2; anything else is a bug and keeps its traceback.
"""

from __future__ import annotations


class InputError(ValueError):
    """Bad input from the user: the message says what is wrong and what to do about it."""
