"""Sweeps, collect and calibrations from Python: the CLI's folders, read
as DataFrames and dicts."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

import gkdem
from conftest import REPO, cli

SWEEP = """
[sweep]
name = "py_two_particle_grid"
scene = "{scene}"

[sweep.grid]
"contacts.mastic_mastic.tensile_strength" = ["1.5 MPa", "2.0 MPa", "2.5 MPa"]
"contacts.mastic_mastic.fracture_energy_mode_i" = ["0.05 N/mm", "0.067 N/mm", "0.09 N/mm"]
"""


def test_a_3x3_sweep_is_a_dataframe_and_collect_agrees(tmp_path: Path) -> None:
    f = tmp_path / "grid.toml"
    f.write_text(SWEEP.format(scene=REPO / "scenarios/paper/two_particle/gk_bilinear.toml"))
    plan = gkdem.sweep_plan(f, out=tmp_path / "sw")
    assert "9 variants" in plan or plan.count("\n") >= 9, plan
    df = gkdem.sweep(f, out=tmp_path / "sw", backend="cpu")
    assert len(df) == 9
    # Every variant ran to its end: broken, or at the end strain.
    assert df["end_reason"].str.contains("contact broke|reached time.end_strain").all(), df["end_reason"]
    peak = "peak_stress_pa"
    assert peak in df.columns, list(df.columns)
    # The peak grows with the strength at every fracture energy.
    key_s = "contacts.mastic_mastic.tensile_strength"
    key_g = "contacts.mastic_mastic.fracture_energy_mode_i"
    for _, g in df.groupby(key_g):
        assert list(g.sort_values(key_s)[peak]) == sorted(g[peak])
    again = gkdem.collect(tmp_path / "sw")
    assert again.equals(df)
    # Each variant's folder opens as a run, whose summary the row repeats.
    for _, row in df.iterrows():
        run = gkdem.Run(tmp_path / "sw" / row["scene"])
        assert run.summary[peak] == row[peak]


CAL = """
[calibration]
name = "py_two_particle"
scene = "{scene}"
seed = 3

[[calibration.parameter]]
key = "contacts.mastic_mastic.tensile_strength"
bounds = ["1 MPa", "4 MPa"]
start = "2.8 MPa"

[[calibration.parameter]]
key = "contacts.mastic_mastic.fracture_energy_mode_i"
bounds = ["0.02 N/mm", "0.2 N/mm"]
start = "0.04 N/mm"
log = true

[[calibration.target]]
curve = "{target}"
x = "strain"
y = "stress"

[calibration.optimiser]
population = 4
generations = 2
"""


def test_a_calibration_from_python_is_the_cli_calibration(tmp_path: Path, gkdem_bin: str) -> None:
    f = tmp_path / "cal.toml"
    f.write_text(CAL.format(scene=REPO / "scenarios/paper/two_particle/gk_bilinear.toml",
                            target=REPO / "scenarios/calibration/two_particle_bilinear_target.csv"))
    assert gkdem.check_calibration(f) == "py_two_particle"
    cal = gkdem.calibrate(f, out=tmp_path / "py", backend="cpu")
    cli(gkdem_bin, "calibrate", str(f), "--out", str(tmp_path / "cli"), "--backend", "cpu", "--quiet")
    theirs = json.loads((tmp_path / "cli" / "calibration.json").read_text())
    assert cal.report["runs"] == theirs["runs"] == 8
    assert [e["objective"] for e in cal.report["evaluations"]] == [e["objective"] for e in theirs["evaluations"]]
    assert cal.report["best"]["parameters"] == theirs["best"]["parameters"]
    assert set(cal.best) == {"contacts.mastic_mastic.tensile_strength", "contacts.mastic_mastic.fracture_energy_mode_i"}
    ev = cal.evaluations()
    assert len(ev) == 8 and ev["objective"].min() == cal.report["best"]["objective"]
    assert cal.best_run.finished
    bad = tmp_path / "bad.toml"
    bad.write_text(f.read_text().replace('bounds = ["1 MPa", "4 MPa"]', 'bounds = ["4 MPa", "1 MPa"]'))
    with pytest.raises(gkdem.SceneError) as info:
        gkdem.check_calibration(bad)
    assert "bounds" in info.value.key
