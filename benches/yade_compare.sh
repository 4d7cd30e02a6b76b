#!/usr/bin/env bash
# The side-by-side CPU comparison (issue 11): gkdem's CPU stepper on the
# reduced mastic GK-Bilinear scene (shear and rotation on) against Yade's
# CPM bonded-sphere law on a tension test of ~8,000 spheres / ~48,000
# interactions, on this machine, in this run, with one and all threads.
#
#   benches/yade_compare.sh [STEPS] [ROUNDS]   # defaults 2000, 3
#
# Each figure is the median of ROUNDS timed rounds of STEPS steps (one
# continuing run a code and thread count): this machine's neighbours slow
# some rounds down, for both codes alike.
#
# Needs `yade` (Debian: apt-get install yade); without it, says so and
# exits 0 after gkdem's figure. Prints `ratio_gkdem_over_yade: X` last.
set -euo pipefail
cd "$(dirname "$0")/.."
STEPS="${1:-2000}"
ROUNDS="${2:-3}"
THREADS="$(nproc)"
cargo build --release --locked -q
GKDEM=target/release/gkdem
SCENE=scenarios/paper/mastic/reduced_gk_bilinear.toml
rate() { grep -E "^$1" | tail -1 | awk '{print $2}'; }

o1=$(RAYON_NUM_THREADS=1 $GKDEM bench "$SCENE" --backend cpu --steps "$STEPS" --rounds "$ROUNDS")
on=$(RAYON_NUM_THREADS="$THREADS" $GKDEM bench "$SCENE" --backend cpu --steps "$STEPS" --rounds "$ROUNDS")
g1=$(echo "$o1" | rate contact_updates_per_s:)
gn=$(echo "$on" | rate contact_updates_per_s:)
echo "gkdem_cpu_1_thread_contact_updates_per_s: $g1   ($(echo "$o1" | grep -E '^rounds:' || true))"
echo "gkdem_cpu_${THREADS}_threads_contact_updates_per_s: $gn   ($(echo "$on" | grep -E '^rounds:' || true))"
if ! command -v yade >/dev/null; then
    echo "yade: not installed (apt-get install yade); no comparison"
    exit 0
fi
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
best=0
for j in 1 "$THREADS"; do
    out=$(cd "$tmp" && yade -n -x -j "$j" "$OLDPWD/benches/yade_cpm.py" "$STEPS" "$ROUNDS" 2>&1)
    y=$(echo "$out" | rate yade_interaction_updates_per_s:)
    n=$(echo "$out" | grep -E "^yade_(spheres|interactions|rounds):" | tr '\n' ' ')
    echo "yade_cpm_${j}_threads_interaction_updates_per_s: $y   ($n)"
    best=$(python3 -c "print(max($best, $y))")
done
python3 -c "print('ratio_gkdem_over_yade: %.1f  (gkdem on $THREADS threads / the faster Yade run)' % ($gn / $best))"
