#!/usr/bin/env python3
"""The assembly against the macroscopic GK model: a run of
scenarios/verify/assembly_table8_wlf.toml (Table 8's chain, height 80 mm)
against the closed-form response of the same chain at the run's
temperature (a_T from summary.json) to the same constant strain rate,
sample by sample.

    target/release/gkdem run --backend cpu --out out/asm15 scenarios/verify/assembly_table8_wlf.toml \
        --set 'loading.temperature="15 °C"'
    scripts/assembly_check.py out/asm15
"""
import csv, json, math, sys
run = sys.argv[1]
s = json.load(open(f"{run}/summary.json"))
m = s["materials"]["mastic_mastic"]
a_t = m["shift_factor"]
Em, Cm = 3.12e9, 3.14e8 * a_t
K = [(1.90e8, 6.71e9 * a_t), (8.00e8, 4.27e9 * a_t), (2.15e10, 8.36e8 * a_t)]
rate = s["velocity_m_per_s"] / 0.080
rows = list(csv.DictReader(open(f"{run}/stress_strain.csv")))
# Exact integration of the chain under constant strain rate: dσ/dt =
# E_m (ε̇ − σ/C_m − Σ dε_k/dt), C_k dε_k/dt = σ − E_k ε_k; small RK4 steps.
def deriv(sig, eps):
    dk = [(sig - E * e) / C for (E, C), e in zip(K, eps)]
    return Em * (rate - sig / Cm - sum(dk)), dk
t_end = float(rows[-1]["time_s"])
h = min(C / E for E, C in K + [(Em, Cm)]) / 50
n = int(t_end / h) + 1
h = t_end / n
sig, eps, t = 0.0, [0.0] * 3, 0.0
out = [(0.0, 0.0)]
for _ in range(n):
    k1s, k1e = deriv(sig, eps)
    k2s, k2e = deriv(sig + h / 2 * k1s, [e + h / 2 * d for e, d in zip(eps, k1e)])
    k3s, k3e = deriv(sig + h / 2 * k2s, [e + h / 2 * d for e, d in zip(eps, k2e)])
    k4s, k4e = deriv(sig + h * k3s, [e + h * d for e, d in zip(eps, k3e)])
    sig += h / 6 * (k1s + 2 * k2s + 2 * k3s + k4s)
    eps = [e + h / 6 * (a + 2 * b + 2 * c + d) for e, a, b, c, d in zip(eps, k1e, k2e, k3e, k4e)]
    t += h
    out.append((t, sig))
def macro(t):
    i = min(int(t / h), len(out) - 2)
    (t0, s0), (t1, s1) = out[i], out[i + 1]
    return s0 + (s1 - s0) * (t - t0) / (t1 - t0)
ratios = []
for r in rows:
    e = float(r["strain"])
    if e <= 0:
        continue
    t = float(r["time_s"])
    ratios.append((e, float(r["stress_gross_pa"]) / macro(t), float(r["stress_gross_pa"]), macro(t)))
half = [x for x in ratios if x[0] >= 0.5 * ratios[-1][0]]
mean = sum(x[1] for x in half) / len(half)
print(f"T = {m['temperature_k'] - 273.15:.2f} °C, a_T = {a_t:.4e}, samples {len(ratios)}; "
      f"ratio σ_assembly/σ_macro over the second half of the run: mean {mean:.4f}, "
      f"min {min(x[1] for x in half):.4f}, max {max(x[1] for x in half):.4f}; at the end {ratios[-1][1]:.4f} "
      f"(σ_assembly {ratios[-1][2]/1e6:.4f} MPa, σ_macro {ratios[-1][3]/1e6:.4f} MPa at strain {ratios[-1][0]:.2e})")
