"""Readers of tabular logs: the contract's ``log.csv`` (or any CSV with ``--columns``) and MATLAB
``.mat`` files (via SciPy)."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pandas as pd

from vass.logs.model import KNOWN_COLUMNS
from vass_base.errors import InputError


def parse_column_map(text: str | None) -> dict[str, str]:
    """Parse ``--columns`` text ``t=stamp,x=pos_x`` into ``{"t": "stamp", "x": "pos_x"}``.

    Keys are the contract's names (:data:`vass.logs.model.KNOWN_COLUMNS`), values the file's.

    Parameters
    ----------
    text
        ``NAME=COLUMN`` pairs separated by commas; None or empty for none.

    Raises
    ------
    InputError
        On a malformed pair or an unknown contract name.
    """
    if not text:
        return {}
    mapping: dict[str, str] = {}
    for pair in text.split(","):
        pair = pair.strip()
        if not pair:
            continue
        key, sep, value = pair.partition("=")
        key, value = key.strip(), value.strip()
        if not sep or not key or not value:
            raise InputError(f"column map: {pair!r} is not NAME=COLUMN; write e.g. "
                             "t=stamp,x=pos_x,y=pos_y,theta=yaw")
        if key not in KNOWN_COLUMNS:
            raise InputError(f"column map: {key!r} is not one of {', '.join(KNOWN_COLUMNS)}")
        mapping[key] = value
    return mapping


def rename_columns(table: pd.DataFrame, columns: dict[str, str], source: str) -> pd.DataFrame:
    """Rename the file's columns to the contract's names as ``columns`` says."""
    missing = [v for v in columns.values() if v not in table.columns]
    if missing:
        have = ", ".join(map(str, table.columns[:12]))
        raise InputError(f"log {source} has no column {', '.join(map(repr, missing))} named in "
                         f"the column map (it has: {have})")
    inverse = {v: k for k, v in columns.items()}
    # a file column that clashes with a contract name we map onto is dropped, not duplicated
    clash = [c for c in table.columns if c in columns and c not in inverse]
    return table.drop(columns=clash).rename(columns=inverse)


def read_csv_table(path: str | os.PathLike[str], columns: dict[str, str] | None = None
                   ) -> pd.DataFrame:
    """Read a CSV log into a table with the contract's column names (not yet validated).

    Raises
    ------
    InputError
        If the file is missing, empty or not CSV.
    """
    path = Path(path)
    try:
        separator = _separator(path)
        table = pd.read_csv(path, skipinitialspace=True, comment="#", sep=separator,
                            decimal="," if separator == ";" and _decimal_comma(path) else ".")
    except FileNotFoundError:
        raise InputError(f"log {str(path)!r} does not exist; check the path") from None
    except PermissionError:
        raise InputError(f"log {str(path)!r} cannot be read (permission denied); check its "
                         "permissions") from None
    except pd.errors.EmptyDataError:
        return pd.DataFrame()
    except (pd.errors.ParserError, UnicodeDecodeError) as exc:
        raise InputError(f"log {str(path)!r} is not a readable CSV ({exc.__class__.__name__}: "
                         f"{str(exc).splitlines()[0]}); give a CSV with a header row") from None
    table.columns = [str(c).strip() for c in table.columns]
    return rename_columns(table, columns or {}, repr(str(path)))


def _first_line(path: Path) -> str:
    with open(path, encoding="utf-8", errors="replace") as handle:
        for line in handle:
            if line.strip() and not line.lstrip().startswith("#"):
                return line
    return ""


def _separator(path: Path) -> str:
    """``;`` for a table written with semicolons (spreadsheets in locales whose decimal mark is
    a comma), tab for a tab-separated one, else ``,``."""
    header = _first_line(path)
    counts = {sep: header.count(sep) for sep in (",", ";", "\t")}
    best = max(counts, key=counts.get)
    return best if counts[best] > counts[","] else ","


def _decimal_comma(path: Path) -> bool:
    """Whether a semicolon table writes its numbers with a decimal comma (``0,25``)."""
    with open(path, encoding="utf-8", errors="replace") as handle:
        lines = [line for _, line in zip(range(5), handle, strict=False)][1:]
    return any("," in line for line in lines)


def read_mat_table(path: str | os.PathLike[str], columns: dict[str, str] | None = None
                   ) -> pd.DataFrame:
    """Read a MATLAB ``.mat`` log (format v4 to v7) into a table with the contract's names.

    Accepted layouts: top-level vectors named ``t, x, y, theta, ...`` (or as ``columns`` maps
    them), or one struct holding such vectors as fields.

    Raises
    ------
    InputError
        If the file is missing, is MATLAB v7.3 (HDF5, which SciPy cannot read), or holds no
        usable vectors.
    """
    from scipy.io import loadmat
    from scipy.io.matlab import MatReadError

    path = Path(path)
    if not path.exists():
        raise InputError(f"log {str(path)!r} does not exist; check the path")
    try:
        data = loadmat(path, squeeze_me=True, struct_as_record=False)
    except NotImplementedError:
        raise InputError(f"log {str(path)!r} is a MATLAB v7.3 (HDF5) file; save it with "
                         "save(..., '-v7') or export a CSV") from None
    except PermissionError:
        raise InputError(f"log {str(path)!r} cannot be read (permission denied); check its "
                         "permissions") from None
    except (MatReadError, ValueError, OSError, TypeError, IndexError, UnicodeDecodeError,
            KeyError) as exc:  # SciPy's reader fails in many ways on a file that is not MAT
        reason = " ".join(str(exc).split())[:120] or exc.__class__.__name__
        raise InputError(f"log {str(path)!r} is not a readable MAT file ({reason}); save it "
                         "with save(..., '-v7') or export a CSV") from None
    variables = {k: v for k, v in data.items() if not k.startswith("__")}
    wanted = set(KNOWN_COLUMNS) | set((columns or {}).values())
    vectors = _mat_vectors(variables)
    if not (wanted & set(vectors)):
        for value in variables.values():  # one struct holding the vectors
            if hasattr(value, "_fieldnames"):
                inner = _mat_vectors({f: getattr(value, f) for f in value._fieldnames})
                if wanted & set(inner):
                    vectors = inner
                    break
    if not vectors:
        raise InputError(f"log {str(path)!r} holds no numeric vectors; store t, x, y, theta "
                         "as vectors of equal length")
    if not (wanted & set(vectors)):
        names = ", ".join(sorted(vectors)[:12])
        raise InputError(f"log {str(path)!r} holds the vectors {names} but none of t, x, y, "
                         "theta; name yours with --columns t=NAME,x=NAME,y=NAME,theta=NAME")
    lengths = {len(v) for k, v in vectors.items() if k in wanted}
    if len(lengths) > 1:
        sizes = ", ".join(f"{k}: {len(v)}" for k, v in vectors.items() if k in wanted)
        raise InputError(f"log {str(path)!r}: vectors have different lengths ({sizes}); store "
                         "one sample per row")
    table = pd.DataFrame({k: v for k, v in vectors.items() if k in wanted})
    return rename_columns(table, columns or {}, repr(str(path)))


def _mat_vectors(variables: dict[str, object]) -> dict[str, np.ndarray]:
    out: dict[str, np.ndarray] = {}
    for name, value in variables.items():
        array = np.asarray(value)
        if array.dtype.kind in "biuf" and array.ndim <= 1 and array.size > 1:
            out[name] = array.astype(float).ravel()
        elif array.dtype.kind in "biuf" and array.ndim == 2 and 1 in array.shape:
            out[name] = array.astype(float).ravel()
    return out
