#!/usr/bin/env python3
"""Which contacts of a specimen run broke, by geometry: inside and away from
the crack band, their alignment with the loading axis, face area and gap.

    gkdem specimen SCENE --vtk --out SPEC_DIR [--set ...]   # faces and areas
    scripts/broken_contacts_by_geometry.py RUN_FOLDER SPEC_DIR [BAND_MM [STEP]]

RUN_FOLDER's last `vtk/contacts_<step>.vtu` (or that of STEP) gives each contact's damage and
type, `vtk/particles_000000000.vtu` the reference centres and radii;
SPEC_DIR's `contacts.vtu` (the same scene's specimen) gives the Laguerre face
areas. The particles are matched by position (the model orders them its own
way). BAND_MM (default 8) is the half-height of the band around the notch
plane that counts as the crack. For each contact type it prints, for all
contacts, the broken ones in the band and the broken ones away from it: the
count, the mean |n_z| (1 = along the loading axis), the median face area
over the type's median, and the median d/L (centre distance over
L = r_i + r_j: above 1, Laguerre neighbours that do not touch); then the
share of gapped contacts and the broken fraction by gap. Needs numpy.
"""
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import tomllib  # noqa: E402

from notch_zone_readings import arrays, mm  # noqa: E402


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    run, spec = Path(sys.argv[1]), Path(sys.argv[2])
    band = float(sys.argv[3]) * 1e-3 if len(sys.argv) > 3 else 8e-3
    snap = sorted((run / "vtk").glob("contacts_*.vtu"))[-1]
    if len(sys.argv) > 4:
        snap = run / "vtk" / f"contacts_{int(sys.argv[4]):09d}.vtu"
    ref = arrays(run / "vtk" / "particles_000000000.vtu")
    centres, radius = ref["Points"].reshape(-1, 3), ref["radius"]
    sp = arrays(spec / "particles.vtu")
    sp_centres = sp["Points"].reshape(-1, 3)
    ours, theirs = np.lexsort(centres.T[::-1]), np.lexsort(sp_centres.T[::-1])
    if len(ours) != len(theirs) or not np.allclose(centres[ours], sp_centres[theirs]):
        sys.exit(f"{spec}: not the specimen of {run} (the particle centres differ)")
    to_run = np.empty(len(centres), dtype=np.int64)
    to_run[theirs] = ours
    sc = arrays(spec / "contacts.vtu")
    spec_pairs = to_run[sc["connectivity"].reshape(-1, 2)]
    con = arrays(snap)
    pairs = con["connectivity"].reshape(-1, 2)
    damage, kind = con["damage"], con["type"]

    def key(a):
        return np.minimum(a[:, 0], a[:, 1]) * 10**7 + np.maximum(a[:, 0], a[:, 1])

    order = np.argsort(key(spec_pairs))
    at = order[np.searchsorted(key(spec_pairs)[order], key(pairs)).clip(0, len(order) - 1)]
    if not np.array_equal(key(spec_pairs)[at], key(pairs)):
        sys.exit(f"{spec}: its contacts are not the run's")
    area = sc["area"][at]
    xi, xj = centres[pairs[:, 0]], centres[pairs[:, 1]]
    d = xj - xi
    dist = np.linalg.norm(d, axis=1)
    nz = np.abs(d[:, 2]) / dist
    gap = dist / (radius[pairs[:, 0]] + radius[pairs[:, 1]])
    z_mid = 0.5 * (xi[:, 2] + xj[:, 2])
    # The notch plane: half the specimen's height, as gkdem's notch zone.
    plane = 0.5 * mm(tomllib.loads((run / "scene.resolved.toml").read_text())["specimen"]["height"])
    away = np.abs(z_mid - plane) > band
    broken = damage >= 1.0
    print(f"{run}: snapshot {snap.name}; crack band ±{band * 1e3:g} mm about z = {plane * 1e3:.1f} mm")
    names = {0: "aggregate-aggregate", 1: "aggregate-mastic", 2: "mastic-mastic"}
    for t, name in names.items():
        of_type = kind == t
        if not (of_type & broken).any():
            continue
        med = np.median(area[of_type])
        for label, sel in [
            ("all", of_type),
            ("broken, in the band", of_type & broken & ~away),
            ("broken, away from it", of_type & broken & away),
        ]:
            if not sel.any():
                continue
            print(f"{name:20s} {label:22s} n = {int(sel.sum()):6d}  mean |n_z| {nz[sel].mean():.3f}  "
                  f"area/median {np.median(area[sel]) / med:.2f}  d/L {np.median(gap[sel]):.3f}")
        print(f"{'':20s} gapped (d > L): {100 * np.mean(gap[of_type] > 1):.1f} % of all, "
              f"{100 * np.mean(gap[of_type & broken] > 1):.1f} % of the broken")
        for lo, hi in [(0.0, 1.0), (1.0, 1.2), (1.2, np.inf)]:
            s = of_type & (gap > lo) & (gap <= hi)
            print(f"{'':20s} d/L in ({lo}, {hi}]: {int(s.sum())} contacts, "
                  f"{100 * np.mean(broken[s]):.1f} % broken")


if __name__ == "__main__":
    main()
