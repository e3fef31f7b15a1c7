"""The quick demo that tests/demo/test_demo.py and test_demo_overlap.py both read: ``vass demo
--quick --controllers host,st`` (8 s of 2.7K footage per controller, the whole chain), made once
per session (the two modules are one xdist group, tests/conftest.py).

Two controllers, the second process forced on (:func:`vass.demo.run.overlaps`, whatever the
machine's cores): HOST is tracked, aligned and drawn in the analyst process while ST is rendered.
HOST's figures are those of ``vass demo --quick --controllers host`` (the same footage, tracked
and aligned by the same code; test_demo_overlap.py checks the analyst's track byte for byte
against one made in the test's process), so test_demo.py's accuracy checks read HOST's row.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import pytest

from vass.cli.main import main


@dataclass
class QuickDemo:
    """The demo's folder and the stage lines it said (what ``vass demo`` prints on stderr)."""

    folder: Path
    lines: list[str]


@pytest.fixture(scope="session")
def quick_demo(tmp_path_factory) -> QuickDemo:
    out = tmp_path_factory.mktemp("demo")
    lines: list[str] = []
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr("vass.demo.run.overlaps", lambda config: True)  # on any machine
        patch.setattr("vass.demo.run.print_line", lines.append)  # the CLI's say
        assert main(["demo", "--quick", "--controllers", "host,st", "-o", str(out)]) == 0
    return QuickDemo(out, lines)
