#!/usr/bin/env python3
"""What carries the load across a specimen's mid-height: the normal forces
of the contacts that cross horizontal planes, by contact type, against the
wall force.

    scripts/mid_plane_forces.py RUN_FOLDER [SNAPSHOT_STEP]

Reads the run's last VTK contact snapshot (`vtk/contacts_<step>.vtu`, or the
one at SNAPSHOT_STEP): the particle centres at that step, each contact's
pair, type and normal force (tension positive). For planes at mid-height
and ±4 mm, ±10 mm it sums F_n·|n_z| (the normal force's component along the
loading axis z) over the contacts whose centre line crosses the plane. The
wall force is the gross stress of the sample at that step (stress_strain.csv)
times width × thickness (scene.resolved.toml). What the sum leaves is
carried by the contacts' shear forces, which the snapshots do not hold.
Needs numpy.
"""
import sys

import numpy as np

from vtu_snapshots import arrays, mm, run_and_snapshot  # beside this script


def main():
    run, spec, snap, step = run_and_snapshot(sys.argv, __doc__)
    section = mm(spec["width"]) * mm(spec["thickness"])
    a = arrays(snap)
    centres = a["Points"].reshape(-1, 3)
    ij = a["connectivity"].reshape(-1, 2)
    fn, kind = a["normal_force"], a["type"]
    xi, xj = centres[ij[:, 0]], centres[ij[:, 1]]
    d = xj - xi
    nz = np.abs(d[:, 2]) / np.linalg.norm(d, axis=1)
    along = fn * nz
    rows = [line.split(",") for line in (run / "stress_strain.csv").read_text().splitlines()]
    col = rows[0].index("stress_gross_pa")
    near = min(rows[1:], key=lambda r: abs(int(r[0]) - step))
    wall = float(near[col]) * section
    print(f"{run}: snapshot step {step}; sample at step {near[0]}: "
          f"gross stress {float(near[col]) / 1e6:.4f} MPa, wall force {wall:.1f} N")
    names = ["aggregate-aggregate", "aggregate-mastic", "mastic-mastic"]
    zc = 0.5 * (centres[:, 2].min() + centres[:, 2].max())
    for offset in (-10e-3, -4e-3, 0.0, 4e-3, 10e-3):
        z = zc + offset
        cross = (xi[:, 2] - z) * (xj[:, 2] - z) < 0
        parts = [f"{n} {int(np.sum(cross & (kind == t)))} contacts {along[cross & (kind == t)].sum():9.1f} N"
                 for t, n in enumerate(names)]
        total = along[cross].sum()
        print(f"plane {offset * 1e3:+5.1f} mm: " + "; ".join(parts)
              + f"; all {total:.1f} N = {100 * total / wall:.0f} % of the wall force")


if __name__ == "__main__":
    main()
