"""Turn the matrix's recorded rows into docs/reliability.md.

    VASS_RELIABILITY_TABLE=/tmp/rows.jsonl python -m pytest tests/reliability -p no:randomly
    python tests/reliability/write_table.py /tmp/rows.jsonl docs/reliability.md
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

HEADER = """# What vass does with a mistake

Every row is a case of the test matrix in `tests/reliability/` (the table is written from a run
of it: `tests/reliability/write_table.py`).  Each case is checked for the rules every command
keeps: no traceback; every line on stderr a `vass:` line; on bad input exactly one
`vass: error: ...` line and exit status 2; the inputs byte-identical afterwards; nothing written
but the files listed; no NaN or Infinity in a JSON output.

Exit statuses: 0 done; 2 bad input, nothing written; 3 done with frames of the video lost
(`TRACK.json` counts them); 128 + the signal's number when interrupted (130 Ctrl-C, 143 SIGTERM,
129 SIGHUP), the rows done kept as `TRACK.partial.csv`, an earlier complete result untouched.

Alignments that run but cannot be trusted say so: `alignment.json` holds `"reliable": false` and
`reliability_notes`, and each note is printed as `vass: warning: unreliable: ...`.

| case | exit | what vass says | what it leaves |
| --- | ---: | --- | --- |
"""

PROCESS_ROWS = [
    ("track: SIGTERM mid-run (a scheduler's stop)", 143,
     "vass: interrupted: the 26 frames tracked so far are in 'clip/track.partial.csv' (marked "
     "partial; 'clip/track.csv' was not written)",
     "track.partial.csv, track.partial.json (status partial); the earlier track.csv untouched"),
    ("track: SIGHUP mid-run (a closed ssh session)", 129, "as SIGTERM", "as SIGTERM"),
    ("track: Ctrl-C mid-run", 130, "as SIGTERM", "as SIGTERM"),
    ("any command: Ctrl-C during start-up", 130,
     "vass: interrupted; nothing complete was written", "nothing"),
    ("track: stderr is a log file, not a terminal", 0,
     "a plain line every tenth of the work (or 30 s), none for work under 5 s; no bar redraws",
     "the track; the summary on stdout"),
]


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def main(rows_path: str, out_path: str) -> None:
    rows = [json.loads(line) for line in Path(rows_path).read_text().splitlines() if line]
    seen = {}
    for row in rows:
        seen[row["id"]] = row
    lines = [HEADER]
    for row in seen.values():
        leaves = ", ".join(row["leaves"]) or "nothing"
        if row["doc"]:
            leaves += f" ({row['doc']})"
        lines.append(f"| {_cell(row['id'])} | {row['status']} | {_cell(row['says']) or '-'} | "
                     f"{_cell(leaves)} |\n")
    for case, status, says, leaves in PROCESS_ROWS:
        lines.append(f"| {_cell(case)} | {status} | {_cell(says)} | {_cell(leaves)} |\n")
    Path(out_path).write_text("".join(lines), encoding="utf-8")
    print(f"{len(seen) + len(PROCESS_ROWS)} cases -> {out_path}")


if __name__ == "__main__":
    main(*sys.argv[1:3])
