"""Machine-readable figures of the benchmarks, for ``benchmarks/collect.py``.

Each benchmark prints its human lines and, for each headline figure, one line

    RESULT <name> <value> <unit> <baseline> <ratio> | <what it is>

``baseline`` is the figure it is measured against in the same run (``-`` when it has none),
``ratio`` value / baseline or the benchmark's own ratio (``-`` when none); the text after ``|``
says what was measured, for the table in ``docs/results.md``.
"""

from __future__ import annotations


def _number(value: float | None) -> str:
    return "-" if value is None else f"{value:.4g}"


def emit(name: str, value: float, unit: str, *, baseline: float | None = None,
           ratio: float | None = None, what: str = "") -> str:
    """Print (and return) the ``RESULT`` line of one figure.

    Parameters
    ----------
    name
        Short identifier, no spaces (``batch_vs_loop``).
    value, unit
        The figure and its unit (``x`` for a ratio, ``s``, ``fps``, ``px``, ...).
    baseline
        The baseline the figure is compared with, measured in the same run.
    ratio
        The figure against its baseline (computed as value / baseline when not given and
        both are there).
    what
        One line saying what the figure is, and its target where there is one.
    """
    if " " in name or not name:
        raise ValueError(f"a result's name has no spaces: {name!r}")
    if ratio is None and baseline:
        ratio = value / baseline
    line = (f"RESULT {name} {_number(value)} {unit.replace(' ', '_') or '-'} "
            f"{_number(baseline)} {_number(ratio)} | {' '.join(what.split())}")
    print(line, flush=True)
    return line
