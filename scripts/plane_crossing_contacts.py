#!/usr/bin/env python3
"""How many contacts a planar crack at the notch plane would break: the
contacts of a specimen whose two centres lie on opposite sides of the notch
plane (half the height), the crossing point between the notch tips, by type
— against a run's broken contacts in the crack band, the share of a crack's
breaks that a perfectly planar crack would account for.

    gkdem specimen SCENE --vtk --out SPEC_DIR [--set ...]
    scripts/plane_crossing_contacts.py SCENE SPEC_DIR [RUN_FOLDER [BAND_MM [STEP]]]

SCENE gives the width, height and notch depth; SPEC_DIR's particles.vtu and
contacts.vtu the centres and the contacts' types. With RUN_FOLDER (its last
`vtk/contacts_<step>.vtu`), also the run's broken contacts within ±BAND_MM
(default 8) of the notch plane by type (as
scripts/broken_contacts_by_geometry.py counts them), their ratio to the
crossing ones, and the broken mastic contacts by distance of their
midpoint from the plane in 1 mm slabs (how wide the crack's band is).
Needs numpy.
"""
import sys
import tomllib
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from vtu_snapshots import arrays, mm, run_and_snapshot  # noqa: E402

NAMES = {0: "aggregate-aggregate", 1: "aggregate-mastic", 2: "mastic-mastic"}


def crossing(centres, pairs, plane, lo, hi):
    """Contacts whose centres lie on opposite sides of z = plane, crossing it
    at lo <= x <= hi."""
    xi, xj = centres[pairs[:, 0]], centres[pairs[:, 1]]
    below_i, below_j = xi[:, 2] < plane, xj[:, 2] < plane
    dz = xj[:, 2] - xi[:, 2]
    t = np.where(dz != 0, (plane - xi[:, 2]) / np.where(dz != 0, dz, 1.0), 0.0)
    x = xi[:, 0] + t * (xj[:, 0] - xi[:, 0])
    return (below_i != below_j) & (x >= lo) & (x <= hi)


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    scene = tomllib.loads(Path(sys.argv[1]).read_text())["specimen"]
    spec = Path(sys.argv[2])
    width, height, notch = mm(scene["width"]), mm(scene["height"]), mm(scene["notch_depth"])
    thickness = mm(scene["thickness"])
    plane, lo, hi = 0.5 * height, notch, width - notch
    sp = arrays(spec / "particles.vtu")
    centres = sp["Points"].reshape(-1, 3)
    sc = arrays(spec / "contacts.vtu")
    pairs, kind = sc["connectivity"].reshape(-1, 2), sc["type"]
    cross = crossing(centres, pairs, plane, lo, hi)
    ligament = (hi - lo) * thickness
    print(f"{spec}: notch plane z = {plane * 1e3:.1f} mm, ligament "
          f"{(hi - lo) * 1e3:.0f} x {thickness * 1e3:.0f} mm = {ligament * 1e6:.0f} mm^2")
    counts = {t: int(np.sum(cross & (kind == t))) for t in NAMES}
    for t, name in NAMES.items():
        print(f"{name:20s} crossing the plane: {counts[t]:6d}  ({counts[t] / (ligament * 1e6):.2f} per mm^2)")
    if len(sys.argv) > 3:
        band = float(sys.argv[4]) * 1e-3 if len(sys.argv) > 4 else 8e-3
        run, _, snap, _ = run_and_snapshot([sys.argv[0], *sys.argv[3:4], *sys.argv[5:6]], __doc__)
        ref = arrays(run / "vtk" / "particles_000000000.vtu")
        rc = ref["Points"].reshape(-1, 3)
        con = arrays(snap)
        rp, damage, rkind = con["connectivity"].reshape(-1, 2), con["damage"], con["type"]
        z_mid = 0.5 * (rc[rp[:, 0], 2] + rc[rp[:, 1], 2])
        in_band = np.abs(z_mid - plane) <= band
        run_cross = crossing(rc, rp, plane, lo, hi)
        # The ratios below set the run's breaks against SPEC_DIR's crossing
        # counts: they mean something only if SPEC_DIR is the run's specimen.
        run_counts = {t: int(np.sum(run_cross & (rkind == t))) for t in NAMES}
        if len(rc) != len(centres) or run_counts != counts:
            sys.exit(f"{spec}: not the specimen of {run} ({len(centres)} particles and "
                     f"{counts} plane-crossing contacts against {len(rc)} and {run_counts})")
        broken = damage >= 1.0
        print(f"{run}: {snap.name}, band +-{band * 1e3:g} mm")
        for t, name in NAMES.items():
            b = int(np.sum(broken & in_band & (rkind == t)))
            bc = int(np.sum(broken & run_cross & (rkind == t)))
            c = counts[t]
            print(f"{name:20s} broken in the band {b:6d} = {b / c if c else float('nan'):.2f} x the crossing ones; "
                  f"of the crossing ones broken: {bc} ({100 * bc / c if c else float('nan'):.1f} %)")
        # The crack band's width: broken mastic contacts (aggregate-mastic
        # and mastic-mastic) by |z_mid - plane|, 1 mm slabs, between the
        # notch tips.
        x_mid = 0.5 * (rc[rp[:, 0], 0] + rc[rp[:, 1], 0])
        mastic = (rkind == 1) | (rkind == 2)
        sel = broken & mastic & (x_mid >= lo) & (x_mid <= hi)
        dz = np.abs(z_mid[sel] - plane) * 1e3
        edges = np.arange(0, 11)
        hist, _ = np.histogram(dz, bins=edges)
        print("broken mastic contacts by |z_mid - plane| (mm): "
              + ", ".join(f"{a}-{a + 1}: {h}" for a, h in zip(edges[:-1], hist))
              + f", beyond 10: {int(np.sum(dz >= 10))}")


if __name__ == "__main__":
    main()
