"""The one exception type that means "the user gave us something we cannot use", and the one
warning channel (:class:`VassWarning`).

Every package raises :class:`InputError` for bad input (a file that does not parse, a value out of
range, a path that cannot be written).  The command line turns it into one line on stderr and exit
status 2; anything else is a bug and keeps its traceback.
"""

from __future__ import annotations


class InputError(ValueError):
    """Bad input from the user: the message says what is wrong and what to do about it."""


class VassWarning(UserWarning):
    """Something the user should know about a result that was nevertheless produced.

    The one warning channel of the three packages: library code calls ``warnings.warn`` with
    this class (or a subclass); the command line prints each as one line,
    ``vass: warning: <message>``; a Python caller filters them with :mod:`warnings`.
    """


class SidecarFileWarning(VassWarning):
    """A file found beside an input (a run's ``meta.json`` beside its log, the lit grid's
    ``grid.png`` beside a video) was read without being asked for."""
