"""A run from Python is the CLI's run: the same folder, bit for bit."""

from __future__ import annotations

import json
import threading
from pathlib import Path

import numpy as np
import pytest

import gkdem
from conftest import cli

# What differs between two runs of one scene by design: timings, the
# clock, the command line and the scene file's name.
VARYING = {"wall_s", "contact_updates_per_s", "command_line", "started_utc", "finished_utc", "scene_file"}

# The embedded small notched specimen, stopped at 0.2 % strain (before its
# peak): about 8,000 steps, a few seconds.
SHORT = {"time.end_strain": 0.002}


def same_summary(a: Path, b: Path, also_varying: frozenset = frozenset()) -> None:
    sa = json.loads((a / "summary.json").read_text())
    sb = json.loads((b / "summary.json").read_text())
    assert set(sa) == set(sb)
    for k in sorted(set(sa) - VARYING - also_varying):
        assert sa[k] == sb[k], f"summary `{k}`: {sa[k]!r} (Python) vs {sb[k]!r} (CLI)"


def same_bytes(a: Path, b: Path, name: str) -> None:
    assert (a / name).read_bytes() == (b / name).read_bytes(), f"{name} differs"


def test_specimen_run_equals_the_cli_run_of_its_resolved_scene(tmp_path: Path, gkdem_bin: str) -> None:
    py = gkdem.run(None, SHORT, out=tmp_path / "py", backend="cpu", progress=False)
    cli(gkdem_bin, "run", str(py.path / "scene.resolved.toml"), "--out", str(tmp_path / "cli"),
        "--backend", "cpu", "--quiet")
    c = tmp_path / "cli"
    # The CLI ran the resolved scene, whose end strain is written in: no overrides.
    same_summary(py.path, c, frozenset({"overrides"}))
    for name in ["stress_strain.csv", "damage.csv", "scene.resolved.toml"]:
        same_bytes(py.path, c, name)
    snaps = sorted(p.name for p in (py.path / "vtk").glob("*.vtu"))
    assert snaps and snaps == sorted(p.name for p in (c / "vtk").glob("*.vtu"))
    for s in snaps:
        same_bytes(py.path, c, f"vtk/{s}")
    # The summary says it was run from Python, with the CLI line that repeats it.
    line = py.summary["command_line"]
    assert "gkdem Python package" in line[0] and line[1] == "run"


def test_two_particle_run_equals_the_cli_run(tmp_path: Path, gkdem_bin: str) -> None:
    scene = "scenarios/paper/two_particle/gk_brittle.toml"
    py = gkdem.load(scene, {"contacts.mastic_mastic.tensile_strength": "2.5 MPa"}).run(
        out=tmp_path / "py", backend="cpu", progress=False)
    cli(gkdem_bin, "run", scene, "--set", "contacts.mastic_mastic.tensile_strength=2.5 MPa",
        "--out", str(tmp_path / "cli"), "--backend", "cpu", "--quiet")
    same_summary(py.path, tmp_path / "cli")
    same_bytes(py.path, tmp_path / "cli", "stress_strain.csv")
    assert py.summary["overrides"] == ["contacts.mastic_mastic.tensile_strength=2.5 MPa"]


def test_progress_reaches_the_callback_on_the_calling_thread(tmp_path: Path) -> None:
    reports, threads = [], set()

    def cb(r: dict) -> None:
        reports.append(r)
        threads.add(threading.current_thread() is threading.main_thread())

    run = gkdem.run(None, SHORT, out=tmp_path / "r", backend="cpu", progress=cb)
    assert threads == {True}
    assert reports[-1]["finished"] and sum(r["finished"] for r in reports) == 1
    steps = [r["step"] for r in reports]
    assert steps == sorted(steps)
    assert reports[-1]["step"] == run.summary["steps"]
    assert all(r["total_steps"] == reports[0]["total_steps"] for r in reports)
    assert reports[-1]["strain"] == pytest.approx(run.summary["final_strain"], rel=1e-6)


def test_an_exception_in_the_callback_stops_the_run_with_a_checkpoint(tmp_path: Path) -> None:
    class Stop(Exception):
        pass

    def cb(r: dict) -> None:
        if r["step"] > 2000:
            raise Stop("enough")

    with pytest.raises(Stop):
        gkdem.run(None, SHORT, out=tmp_path / "r", backend="cpu", progress=cb)
    assert (tmp_path / "r" / "checkpoint.bin").exists()
    # The next call is not stopped by the earlier one.
    done = gkdem.resume(tmp_path / "r", backend="cpu", progress=False)
    assert done.finished and done.summary["final_strain"] == pytest.approx(0.002, rel=1e-3)


def test_overrides_as_a_dict_equal_the_set_strings() -> None:
    a = gkdem.load("scenarios/paper/two_particle/gk_bilinear.toml",
                   {"loading.velocity": 2e-05, "contacts.mastic_mastic.adjustment": 1.5, "scene.name": "x"})
    b = gkdem.load("scenarios/paper/two_particle/gk_bilinear.toml",
                   ["loading.velocity=2e-05", "contacts.mastic_mastic.adjustment=1.5", "scene.name=x"])
    assert a.toml == b.toml and a.name == "x"
    assert a.with_overrides({"scene.name": "y"}).name == "y"


def test_estimate_and_check_agree_with_the_run(tmp_path: Path) -> None:
    sc = gkdem.default_scene(SHORT)
    est = sc.estimate()
    checked = sc.check(backend="cpu")
    run = sc.run(out=tmp_path / "r", backend="cpu", progress=False)
    s = run.summary
    assert checked["particles_built"] == s["particles"]
    assert checked["contacts_built"] == sum(
        v for k, v in s["contacts_by_type"].items() if not k.endswith("_wall"))
    # Particles: an upper estimate. Steps: the end strain over the strain a
    # step (this run ends there, before its peak).
    assert est["particles"] >= s["particles"]
    assert est["steps"] == pytest.approx(s["steps"], rel=1e-3)
    assert est["memory_bytes"] > 0 and checked["steps_per_s"] > 0
    # Too big for the memory allowed: refused as the CLI refuses it (exit 2).
    with pytest.raises(gkdem.SceneError, match="GiB of memory") as info:
        sc.estimate(max_memory_gib=1e-6)
    assert info.value.exit_code == 2
    with pytest.raises(gkdem.UsageError):
        sc.estimate(max_memory_gib=-1.0)


def test_two_threads_run_one_after_the_other_with_the_same_results(tmp_path: Path) -> None:
    """The signal flag and the progress hook are process-wide: a second
    run from another thread waits for the first instead of sharing them."""
    scene = gkdem.load("scenarios/paper/two_particle/gk_bilinear.toml")
    errors: list = []

    def one(k: int) -> None:
        try:
            scene.run(out=tmp_path / f"t{k}", backend="cpu", progress=False)
        except BaseException as e:  # noqa: BLE001 - reported below
            errors.append(e)

    threads = [threading.Thread(target=one, args=(k,)) for k in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors
    a, b = (tmp_path / "t0" / "stress_strain.csv").read_bytes(), (tmp_path / "t1" / "stress_strain.csv").read_bytes()
    assert a == b


def test_the_waiting_thread_does_not_spin(tmp_path: Path) -> None:
    """The calling thread only polls (every 50 ms) while the run works on
    its own thread: its CPU time is a small part of the run's wall time,
    with a callback and without (a closed channel once made it spin on a
    core the run needed, 27 % slower)."""
    import time

    for progress in (False, lambda r: None):
        cpu0, wall0 = time.thread_time(), time.perf_counter()
        gkdem.run(None, SHORT, out=tmp_path / f"r{progress is False}", backend="cpu", progress=progress)
        cpu, wall = time.thread_time() - cpu0, time.perf_counter() - wall0
        assert cpu < 0.2 * wall, f"the calling thread used {cpu:.2f} s of CPU in {wall:.2f} s"
