#!/usr/bin/env python3
"""How far a faster setting's stress-strain curve lies from a reference's.

    scripts/curve_gap.py REFERENCE/stress_strain.csv FASTER/stress_strain.csv

At each of the reference's samples over the strain both runs reached, the
faster curve is interpolated linearly at that strain; the largest absolute
difference in each strain band is printed as a share of the higher of the two
runs' peaks (the faster run's, where the reference has not reached its peak
yet), with the highest stress of each over the shared range. The first band
is the start-up transient (docs/RESULTS.md, "What the faster settings cost").
"""
import bisect
import csv
import sys


def load(path):
    rows = list(csv.DictReader(open(path)))
    return [float(r["strain"]) for r in rows], [float(r["stress_gross_pa"]) for r in rows]


def interp(e, strains, stresses):
    k = bisect.bisect_left(strains, e)
    if k <= 0:
        return stresses[0]
    if k >= len(strains):
        return stresses[-1]
    t = (e - strains[k - 1]) / (strains[k] - strains[k - 1])
    return stresses[k - 1] + t * (stresses[k] - stresses[k - 1])


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    ea, sa = load(sys.argv[1])
    eb, sb = load(sys.argv[2])
    peak = max(sa + sb)
    top = min(ea[-1], eb[-1])
    bands = [(0, 0.0005), (0.0005, 0.001), (0.001, 0.0015), (0.0015, 0.002), (0.002, 0.004),
             (0.004, 0.008), (0.008, 0.012), (0.012, 0.016), (0.016, 0.03)]
    for lo, hi in bands:
        gaps = [abs(interp(e, eb, sb) - s) / peak for e, s in zip(ea, sa) if lo <= e < hi and e <= top]
        if gaps:
            print(f"{lo * 100:.2f}-{hi * 100:.2f} %: largest gap {max(gaps):.2e} of the peak ({len(gaps)} samples)")
    ref = max(s for e, s in zip(ea, sa) if e <= top)
    fast = max(s for e, s in zip(eb, sb) if e <= top)
    print(f"shared range to {top * 100:.3f} %; highest stress: reference {ref / 1e6:.4f} MPa, "
          f"faster {fast / 1e6:.4f} MPa ({100 * (fast / ref - 1):+.3f} %)")


if __name__ == "__main__":
    main()
