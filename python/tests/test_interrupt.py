"""Ctrl-C during a run from Python: a real SIGINT to a Python process
running gkdem leaves the CLI's checkpoint; `gkdem.resume` (and `gkdem
resume`) finish the run, and the result equals an uninterrupted run."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import gkdem
from conftest import REPO, cli

SCRIPT = textwrap.dedent(
    """
    import sys, gkdem
    def cb(r):
        if r["step"] > 1500:
            print("stepping", flush=True)
    try:
        gkdem.run(None, {"time.end_strain": 0.002}, out=sys.argv[1], backend="cpu", progress=cb)
    except gkdem.RunInterrupted as e:
        print("interrupted:", e, flush=True)
        sys.exit(130)
    print("not interrupted", flush=True)
    """
)


def test_sigint_leaves_a_resumable_checkpoint(tmp_path: Path, gkdem_bin: str) -> None:
    out = tmp_path / "run"
    env = dict(os.environ, XDG_RUNTIME_DIR=os.environ.get("XDG_RUNTIME_DIR", "/tmp"))
    p = subprocess.Popen([sys.executable, "-c", SCRIPT, str(out)], cwd=REPO, env=env,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert p.stdout is not None
    line = p.stdout.readline()
    assert line.strip() == "stepping", line + p.stderr.read()
    p.send_signal(signal.SIGINT)
    rest, err = p.communicate(timeout=120)
    assert p.returncode == 130, rest + err
    assert "interrupted:" in rest and "gkdem resume" in rest, rest
    assert (out / "checkpoint.bin").exists()
    run = gkdem.Run(out)
    assert run.checkpoint is not None
    stopped_at = run.samples["step"][-1]
    assert 1500 < stopped_at < 7900
    done = gkdem.resume(out, backend="cpu", progress=False)
    # The same run straight through, by the command line.
    cli(gkdem_bin, "run", "--set", "time.end_strain=0.002", "--out", str(tmp_path / "straight"),
        "--backend", "cpu", "--quiet")
    straight = (tmp_path / "straight" / "stress_strain.csv").read_bytes()
    assert (done.path / "stress_strain.csv").read_bytes() == straight
    assert done.summary["steps"] == gkdem.Run(tmp_path / "straight").summary["steps"]


GENERATE = textwrap.dedent(
    """
    import sys, gkdem
    gkdem.set_cache_dir(sys.argv[2])
    sc = gkdem.load("scenarios/paper/mastic/full_gk_bilinear.toml", {"specimen.seed": 77})
    print("generating", flush=True)
    try:
        sc.run(out=sys.argv[1], backend="cpu", progress=False)
    except gkdem.RunInterrupted as e:
        print("interrupted:", e, flush=True)
        sys.exit(130)
    print("not interrupted", flush=True)
    """
)


def test_sigint_during_specimen_generation_keeps_nothing(tmp_path: Path) -> None:
    """The full mastic's packing (about 8 s to generate, 71,000 particles)
    is stopped within seconds, as the CLI stops it: nothing cached."""
    import time

    env = dict(os.environ, XDG_RUNTIME_DIR=os.environ.get("XDG_RUNTIME_DIR", "/tmp"))
    cache = tmp_path / "cache"
    p = subprocess.Popen([sys.executable, "-c", GENERATE, str(tmp_path / "run"), str(cache)], cwd=REPO,
                         env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert p.stdout is not None
    assert p.stdout.readline().strip() == "generating"
    time.sleep(1.0)
    t = time.monotonic()
    p.send_signal(signal.SIGINT)
    rest, err = p.communicate(timeout=60)
    assert p.returncode == 130, rest + err
    assert "nothing of this run was kept" in rest, rest
    assert time.monotonic() - t < 5.0
    assert not any(cache.glob("**/*.bin")) if cache.exists() else True
