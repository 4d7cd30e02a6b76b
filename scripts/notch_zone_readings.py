#!/usr/bin/env python3
"""Notch-zone damage of a specimen run under several readings of the paper's
notch zone ("between the notch tips ... for a total height of 0.80 cm").

    scripts/notch_zone_readings.py RUN_FOLDER [SNAPSHOT_STEP]

Reads the run's VTK snapshots (`vtk/contacts_<step>.vtu`, the last one unless
SNAPSHOT_STEP is given; `vtk/particles_000000000.vtu` for the reference
centres and radii) and the specimen's width, height, notch depth and height
from `scene.resolved.toml`. For each reading it prints the contacts in the
zone, the damage-capable ones among them (those that can carry damage: a law
without cohesion, such as BRM-NT's aggregate-aggregate, has D = 0 throughout
and is left out, as SPEC section 6 does), the mean D over those (the paper's
percentage) and the contacts with D = 1 and D > 0.75 by type (Table 10's
two counts), with the last row the whole specimen, so that each reading's
share of the specimen's damaged contacts can be read against the paper's.

gkdem's own zone takes the centroid of the contact's Laguerre face (from the
specimen file, not in the snapshots); the first reading here, the radical
point on the centre line, is the nearest the snapshots allow, and the script
prints the run's own `damage_notch_zone` at the nearest sample beside it.
Needs numpy.
"""
import sys
import tomllib

import numpy as np

from vtu_snapshots import arrays, mm, run_and_snapshot  # beside this script


def main():
    run, scene, snap, step = run_and_snapshot(sys.argv, __doc__)
    width, height = mm(scene["width"]), mm(scene["height"])
    notch_depth, notch_height = mm(scene["notch_depth"]), mm(scene["notch_height"])
    ref = arrays(run / "vtk" / "particles_000000000.vtu")
    centres = ref["Points"].reshape(-1, 3)
    radius = ref["radius"]
    con = arrays(snap)
    ij = con["connectivity"].reshape(-1, 2)
    damage, kind = con["damage"], con["type"]
    xi, xj = centres[ij[:, 0]], centres[ij[:, 1]]
    ri, rj = radius[ij[:, 0]], radius[ij[:, 1]]
    d = np.linalg.norm(xj - xi, axis=1)
    a_i = (d * d + ri * ri - rj * rj) / (2 * d)
    radical = xi + (xj - xi) * (a_i / d)[:, None]
    mid = 0.5 * (xi + xj)
    zc, half = 0.5 * height, 0.5 * notch_height
    lo, hi = notch_depth, width - notch_depth

    def in_band(p, reach=0.0, half_height=half):
        return (np.abs(p[:, 2] - zc) <= half_height + reach) & (p[:, 0] >= lo) & (p[:, 0] <= hi)

    readings = [
        ("radical point on the centre line", in_band(radical)),
        ("midpoint of the centres in the band", in_band(mid)),
        ("both centres in the band", in_band(xi) & in_band(xj)),
        ("either centre in the band", in_band(xi) | in_band(xj)),
        ("either sphere reaching into the band", in_band(xi, ri) | in_band(xj, rj)),
        ("radical point within +-5 mm", in_band(radical, half_height=5e-3)),
        ("radical point within +-6 mm", in_band(radical, half_height=6e-3)),
        ("radical point within +-7 mm", in_band(radical, half_height=7e-3)),
        ("whole specimen", np.ones_like(damage, dtype=bool)),
    ]
    # A law without cohesion (BRM-NT, "no tension") never takes damage: its
    # contacts are not damage-capable and stay out of the percentage.
    names = ["aggregate-aggregate", "aggregate-mastic", "mastic-mastic"]
    keys = ["aggregate_aggregate", "aggregate_mastic", "mastic_mastic"]
    contacts = tomllib.loads((run / "scene.resolved.toml").read_text())["contacts"]
    no_cohesion = {t for t, k in enumerate(keys) if contacts.get(k, {}).get("law") == "brm_nt"}
    capable = np.ones_like(damage, dtype=bool)
    for t in no_cohesion:
        capable &= kind != t
    print(f"{run}: snapshot step {step}, {len(damage)} contacts; "
          f"laws without cohesion (left out of the percentage): "
          f"{', '.join(names[t] for t in sorted(no_cohesion)) or 'none'}")
    print(f"{'reading':40s} {'contacts':>9s} {'capable':>8s} {'mean D %':>9s} "
          + " ".join(f"{'D=1 ' + n[:6]:>12s}" for n in names)
          + " ".join(f"{'D>.75 ' + n[:6]:>13s}" for n in names))
    for name, zone in readings:
        z = zone & capable
        mean = 100.0 * damage[z].mean() if z.any() else float("nan")
        broken = [int(np.sum(zone & (kind == t) & (damage >= 1.0))) for t in range(3)]
        over = [int(np.sum(zone & (kind == t) & (damage > 0.75))) for t in range(3)]
        print(f"{name:40s} {int(zone.sum()):9d} {int(z.sum()):8d} {mean:9.2f} "
              + " ".join(f"{b:12d}" for b in broken) + " ".join(f"{o:13d}" for o in over))
    csv = run / "stress_strain.csv"
    if csv.exists():
        rows = [line.split(",") for line in csv.read_text().splitlines()]
        head = rows[0]
        col = head.index("damage_notch_zone")
        near = min(rows[1:], key=lambda r: abs(int(r[0]) - step))
        print(f"run's own damage_notch_zone (Laguerre face centroids) at step {near[0]}: "
              f"{100 * float(near[col]):.2f} %")


if __name__ == "__main__":
    main()
