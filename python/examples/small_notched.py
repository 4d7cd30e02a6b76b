"""gkdem from Python, end to end: the small notched mastic specimen (the
embedded default scene) pulled until it cracks, its stress–strain curve and
its damage map with matplotlib, and a 3 × 3 sweep of the contact strength
and fracture energy with the peaks as a DataFrame.

Run from the repository root, after ``pip install ./python``::

    python python/examples/small_notched.py [OUT]      # default out/python_example

It writes ``curve_and_damage.png`` and ``sweep.png`` in OUT and prints the
sweep's table. About 2 minutes on two cores.
"""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files, no window
import matplotlib.pyplot as plt
import numpy as np

import gkdem

REPO = Path(__file__).resolve().parents[2]
OUT = Path(sys.argv[1]) if len(sys.argv) > 1 else Path("out/python_example")


def curve_and_damage(run: gkdem.Run, path: Path) -> None:
    s = run.samples
    peak = run.summary["peak_stress_pa"]
    d = run.damage
    # Contacts drawn at the midpoint of their particles' reference centres.
    ref = run.snapshot(run.snapshot_steps[0]).positions
    mid = 0.5 * (ref[d["particle_i"]] + ref[d["particle_j"]])
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.6))
    a.plot(100 * s["strain"], s["stress_gross_pa"] / 1e6, label="gross stress")
    a.plot(100 * s["strain"], s["stress_net_pa"] / 1e6, label="net stress", alpha=0.7)
    a.axhline(peak / 1e6, ls=":", c="grey")
    a.set(xlabel="strain (%)", ylabel="stress (MPa)", title=f"{run.summary['scene']}: peak {peak / 1e6:.3f} MPa")
    a.legend()
    order = np.argsort(d["damage_at_peak"])
    sc = b.scatter(1e3 * mid[order, 0], 1e3 * mid[order, 2], c=d["damage_at_peak"][order], s=4, cmap="inferno_r",
                   vmin=0, vmax=1)
    b.set(xlabel="x (mm)", ylabel="z (mm)", title="damage D at the peak", aspect="equal")
    fig.colorbar(sc, ax=b, label="D")
    fig.tight_layout()
    fig.savefig(path, dpi=120)


SWEEP = """
[sweep]
name = "python_example_sweep"
scene = "{scene}"

[sweep.grid]
"contacts.mastic_mastic.tensile_strength" = ["5 MPa", "6.12 MPa", "7.5 MPa"]
"contacts.mastic_mastic.fracture_energy_mode_i" = ["0.25 N/mm", "0.35 N/mm", "0.45 N/mm"]
"""


def sweep_plot(df, folder: Path, path: Path) -> None:
    ks, kg = "contacts.mastic_mastic.tensile_strength", "contacts.mastic_mastic.fracture_energy_mode_i"
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.6))
    for _, row in df.iterrows():
        s = gkdem.Run(folder / row["scene"]).samples
        a.plot(100 * s["strain"], s["stress_gross_pa"] / 1e6, lw=1, label=f"{row[ks]}, {row[kg]}")
    a.set(xlabel="strain (%)", ylabel="gross stress (MPa)", title="3 × 3 sweep")
    a.legend(fontsize=7)
    table = df.pivot(index=kg, columns=ks, values="peak_stress_pa") / 1e6
    im = b.imshow(table.values, origin="lower", cmap="viridis")
    b.set_xticks(range(len(table.columns)), table.columns)
    b.set_yticks(range(len(table.index)), table.index)
    for (i, j), v in np.ndenumerate(table.values):
        b.text(j, i, f"{v:.2f}", ha="center", va="center", color="w")
    b.set(xlabel="tensile strength σ_t", ylabel="fracture energy G_I", title="peak gross stress (MPa)")
    fig.colorbar(im, ax=b)
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def main() -> None:
    OUT.mkdir(parents=True, exist_ok=True)
    run = gkdem.run(out=OUT / "run", backend="cpu")  # the embedded default scene
    print(f"{run}: peak {run.summary['peak_stress_pa'] / 1e6:.4f} MPa at strain {run.summary['strain_at_peak']:.5f},"
          f" {run.summary['steps']} steps in {run.summary['wall_s']:.1f} s")
    curve_and_damage(run, OUT / "curve_and_damage.png")
    f = OUT / "sweep.toml"
    f.write_text(SWEEP.format(scene=REPO / "scenarios/studies/small_notched_gk_bilinear.toml"))
    df = gkdem.sweep(f, out=OUT / "sweep", backend="cpu")
    cols = ["contacts.mastic_mastic.tensile_strength", "contacts.mastic_mastic.fracture_energy_mode_i",
            "peak_stress_pa", "strain_at_peak", "wall_s"]
    print(df[cols].to_string(index=False))
    sweep_plot(df, OUT / "sweep", OUT / "sweep.png")
    print(f"plots in {OUT}")


if __name__ == "__main__":
    main()
