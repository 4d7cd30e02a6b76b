"""Shared fixtures: the repository (scenes are read from it), the gkdem
binary of the same checkout (for the CLI comparisons), and a process-wide
thread count equal to the CLI's."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def repo() -> Path:
    return REPO


@pytest.fixture(scope="session")
def gkdem_bin() -> str:
    """`GKDEM_BIN` (tests/python.rs passes cargo's binary), else the
    checkout's debug or release build, else `gkdem` on PATH."""
    env = os.environ.get("GKDEM_BIN")
    if env:
        return env
    for c in (REPO / "target/release/gkdem", REPO / "target/debug/gkdem"):
        if c.exists():
            return str(c)
    found = shutil.which("gkdem")
    if found:
        return found
    pytest.fail("no gkdem binary: set GKDEM_BIN or build it (cargo build)")


@pytest.fixture(autouse=True)
def _in_repo(monkeypatch: pytest.MonkeyPatch) -> None:
    """Scenes name their files relative to the repository, as the CLI tests do."""
    monkeypatch.chdir(REPO)


def cli(gkdem_bin: str, *args: str, check: bool = True) -> subprocess.CompletedProcess:
    env = dict(os.environ)
    env.setdefault("XDG_RUNTIME_DIR", "/tmp")
    p = subprocess.run([gkdem_bin, *args], cwd=REPO, env=env, capture_output=True, text=True)
    if check and p.returncode != 0:
        raise AssertionError(f"gkdem {' '.join(args)}: exit {p.returncode}\n{p.stderr}")
    return p
