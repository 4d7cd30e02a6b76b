"""A run folder read from Python holds what its files hold, bit for bit:
checked against the files parsed here with the standard library (csv,
json, xml.etree and float(), which is correctly rounded)."""

from __future__ import annotations

import csv
import json
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

import gkdem
from conftest import cli


@pytest.fixture(scope="module")
def cli_run(tmp_path_factory: pytest.TempPathFactory, gkdem_bin: str) -> Path:
    """A small notched run made by the command line (the reader must not
    depend on who wrote the folder)."""
    out = tmp_path_factory.mktemp("cli") / "run"
    cli(gkdem_bin, "run", "--set", "time.end_strain=0.002", "--out", str(out), "--backend", "cpu", "--quiet")
    return out


def csv_columns(path: Path) -> dict:
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    head, body = rows[0], rows[1:]
    return {h: [r[k] for r in body] for k, h in enumerate(head)}


def test_samples_summary_and_table10_match_the_files(cli_run: Path) -> None:
    run = gkdem.Run(cli_run)
    assert run.kind == "specimen" and run.finished
    assert run.summary == json.loads((cli_run / "summary.json").read_text())
    cols = csv_columns(cli_run / "stress_strain.csv")
    a = run.samples
    assert list(a.dtype.names) == list(cols)
    for name, text in cols.items():
        expect = np.array([float(t) for t in text])
        assert np.array_equal(a[name].astype(float), expect), name
    assert a["step"].dtype == np.int64 and a["strain"].dtype == np.float64
    df = run.samples_frame()
    assert list(df.columns) == list(cols) and len(df) == len(a)
    t10 = run.table10
    assert t10["whole"] == run.summary["table10_whole"]
    assert run.table10_frame().loc[("whole", "all"), "contacts"] == t10["whole"]["all"]["contacts"]


def test_damage_matches_damage_csv_and_the_last_snapshot(cli_run: Path) -> None:
    run = gkdem.Run(cli_run)
    d = run.damage
    cols = csv_columns(cli_run / "damage.csv")
    for name, text in cols.items():
        expect = np.array([float(t) if t else np.nan for t in text])
        assert np.array_equal(d[name].astype(float), expect, equal_nan=True), name
    last = run.snapshot()
    # damage.csv's final column is the contacts' D at the end; the last
    # snapshot is taken at the last step.
    assert len(d) == len(last.damage)
    assert np.array_equal(last.contacts, np.stack([d["particle_i"], d["particle_j"]], axis=1))
    assert np.array_equal(run.damage_at_peak, d["damage_at_peak"])


def vtu_arrays(path: Path) -> dict:
    root = ET.parse(path).getroot()
    out = {}
    for a in root.iter("DataArray"):
        vals = [float(t) for t in (a.text or "").split()]
        ncomp = int(a.get("NumberOfComponents", "1"))
        arr = np.array(vals)
        out[a.get("Name")] = arr.reshape(-1, ncomp) if ncomp > 1 else arr
    return out


def test_snapshot_arrays_match_the_vtu_files(cli_run: Path) -> None:
    run = gkdem.Run(cli_run)
    steps = run.snapshot_steps
    assert len(steps) >= 2 and steps == sorted(steps)
    for step in (steps[0], steps[-1]):
        s = run.snapshot(step)
        p = vtu_arrays(cli_run / "vtk" / f"particles_{step:09d}.vtu")
        c = vtu_arrays(cli_run / "vtk" / f"contacts_{step:09d}.vtu")
        assert np.array_equal(s.positions, p["Points"])
        assert np.array_equal(s.displacement, p["displacement"])
        assert np.array_equal(s.radius, p["radius"])
        assert np.array_equal(s.particle_damage, p["damage"])
        assert np.array_equal(s.damage, c["damage"])
        assert np.array_equal(s.normal_force, c["normal_force"])
        assert np.array_equal(s.contacts.ravel(), c["connectivity"])
        assert s.strain == p["strain"][0] and s.time_s == p["time_s"][0]
        # Views of the extension's buffers, not copies.
        assert not s.positions.flags.writeable and not s.positions.flags.owndata
    with pytest.raises(gkdem.OutputError, match="no snapshot at step"):
        run.snapshot(steps[0] + 1)


def test_a_damaged_or_foreign_folder_is_refused_with_its_path(tmp_path: Path, cli_run: Path) -> None:
    with pytest.raises(gkdem.OutputError, match="not a gkdem run folder"):
        gkdem.Run(tmp_path)
    bad = tmp_path / "bad"
    bad.mkdir()
    for f in ("summary.json", "scene.resolved.toml"):
        (bad / f).write_bytes((cli_run / f).read_bytes())
    text = (cli_run / "stress_strain.csv").read_text().splitlines()
    (bad / "stress_strain.csv").write_text("\n".join(text[:5] + [text[5][:17]]) + "\n")
    with pytest.raises(gkdem.OutputError, match=r"line 6: .* fields"):
        gkdem.Run(bad).samples
    (bad / "stress_strain.csv").write_text(text[0] + "\n" + text[1].replace(",", ",x", 1) + "\n")
    with pytest.raises(gkdem.OutputError, match=r"is not a number"):
        gkdem.Run(bad).samples
    (bad / "vtk").mkdir()
    (bad / "vtk" / "particles_000000000.vtu").write_text("<VTKFile><DataArray Name=\"Points\" format=\"ascii\" type=\"Float64\">1 2")
    with pytest.raises(gkdem.OutputError, match="truncated"):
        gkdem.Run(bad).snapshot()
