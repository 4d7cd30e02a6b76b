#!/usr/bin/env python3
"""Broken aggregate-aggregate contacts of a run by the pair's gap and its
alignment with the loading axis, and among the N closest pairs (Table 6's
count for the paper's packing, 5,414, by default).

    scripts/aggregate_pair_breaks.py RUN_FOLDER [SNAPSHOT_STEP] [N]

Reads the run's contact snapshot (`vtk/contacts_<step>.vtu`, the last one
unless SNAPSHOT_STEP is given; type 0 = aggregate-aggregate) and the
reference centres and radii (`vtk/particles_000000000.vtu`). The gap is
the centres' distance less the sum of the radii (negative where the
spheres overlap); the loading axis is z. Needs numpy.
"""
import sys

import numpy as np

from vtu_snapshots import arrays, run_and_snapshot  # beside this script


def main():
    run, _scene, snap, step = run_and_snapshot(sys.argv[:3], __doc__)
    closest = int(sys.argv[3]) if len(sys.argv) > 3 else 5414
    ref = arrays(run / "vtk" / "particles_000000000.vtu")
    centres, radius = ref["Points"].reshape(-1, 3), ref["radius"]
    con = arrays(snap)
    ij = con["connectivity"].reshape(-1, 2)
    aa = con["type"] == 0
    i, j = ij[aa, 0], ij[aa, 1]
    broken = con["damage"][aa] >= 1.0
    dv = centres[j] - centres[i]
    d = np.linalg.norm(dv, axis=1)
    gap = d - (radius[i] + radius[j])
    cos2 = (dv[:, 2] / d) ** 2
    print(f"{snap} (step {step}): {aa.sum()} aggregate-aggregate contacts, {broken.sum()} broken")

    def row(label, m):
        n = int(m.sum())
        share = 100.0 * broken[m].mean() if n else 0.0
        print(f"  {label:<40} {n:>6} pairs {int(broken[m].sum()):>6} broken ({share:.1f} %)")

    edges_mm = [-np.inf, 0.0, 0.25, 0.5, 0.85, np.inf]
    for a, b in zip(edges_mm[:-1], edges_mm[1:]):
        row(f"gap in ({a}, {b}] mm", (gap > a * 1e-3) & (gap <= b * 1e-3))
    for a, b in [(0.0, 0.25), (0.25, 0.5), (0.5, 0.75), (0.75, 1.01)]:
        row(f"cos^2 to the axis in [{a}, {b})", (cos2 >= a) & (cos2 < b))
    n = min(closest, int(aa.sum()))
    near = np.zeros_like(broken)
    near[np.argsort(gap, kind="stable")[:n]] = True
    row(f"the {n} closest (gap <= {gap[near].max() * 1e3:.3f} mm)", near)


if __name__ == "__main__":
    main()
