"""The package as installed: imported from the wheel (not the source tree)
where tests/python.rs says a wheel was installed, typed, versioned."""

from __future__ import annotations

import os
from pathlib import Path

import gkdem
from conftest import REPO


def test_imported_from_the_installed_wheel_when_one_was_built() -> None:
    where = Path(gkdem._gkdem.__file__).resolve()
    if os.environ.get("GKDEM_PYTHON_WHEEL"):
        assert REPO / "python" not in where.parents, f"gkdem imported from the source tree: {where}"
    assert (Path(gkdem.__file__).parent / "py.typed").exists()


def test_version_and_commit_are_the_library_s() -> None:
    assert gkdem.__version__ == "0.1.0"
    assert len(gkdem.source_commit) >= 7
    assert gkdem.threads() >= 1
    assert "CPU" in gkdem.machine() or "cpu" in gkdem.machine().lower()
