"""Test helpers shared across the test folders, imported as ``helpers.<module>`` (pytest puts
``tests/`` on the path: ``pythonpath`` in pyproject.toml).  The one way of sharing them: no
``sys.path`` edits, no loading by file name, no imports from a ``conftest``."""
