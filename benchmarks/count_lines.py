"""Lines of product code (vass_base, calib, sim, vass) at a git revision.

    python benchmarks/count_lines.py [REV ...]

Prints, per revision, the Python files, their lines, the non-blank lines that are not comments,
and those without docstrings (lines that only hold a string statement).
"""

from __future__ import annotations

import io
import subprocess
import sys
import tokenize

PACKAGES = ("vass_base", "calib", "sim", "vass")
AFTER = (tokenize.NEWLINE, tokenize.INDENT, tokenize.DEDENT, tokenize.NL)


def _docstring_lines(source: str) -> set[int]:
    """Line numbers of string statements (docstrings and bare strings)."""
    lines: set[int] = set()
    previous = None
    for token in tokenize.generate_tokens(io.StringIO(source).readline):
        if token.type == tokenize.STRING and (previous is None or previous.type in AFTER):
            lines.update(range(token.start[0], token.end[0] + 1))
        if token.type != tokenize.COMMENT:
            previous = token
    return lines


def count(revision: str) -> dict[str, int]:
    """``files``, ``lines``, ``code`` (non-blank, non-comment) and ``without_docstrings``."""
    names = subprocess.run(["git", "ls-tree", "-r", "--name-only", revision, *PACKAGES],
                           capture_output=True, text=True, check=True).stdout.split()
    out = {"files": 0, "lines": 0, "code": 0, "without_docstrings": 0}
    for name in (n for n in names if n.endswith(".py")):
        source = subprocess.run(["git", "show", f"{revision}:{name}"], capture_output=True,
                                text=True, check=True).stdout
        lines = source.splitlines()
        code = [i for i, line in enumerate(lines, 1)
                if line.strip() and not line.strip().startswith("#")]
        docs = _docstring_lines(source)
        out["files"] += 1
        out["lines"] += len(lines)
        out["code"] += len(code)
        out["without_docstrings"] += sum(1 for i in code if i not in docs)
    return out


def main(revisions: list[str]) -> None:
    for revision in revisions or ["HEAD"]:
        figures = count(revision)
        print(f"{revision}: {figures['files']} files, {figures['lines']} lines, "
              f"{figures['code']} non-blank non-comment, "
              f"{figures['without_docstrings']} without docstrings")


if __name__ == "__main__":
    main(sys.argv[1:])
