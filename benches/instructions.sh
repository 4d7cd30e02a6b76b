#!/usr/bin/env bash
# Instructions per contact update of the CPU stepper, counted by Valgrind's
# cachegrind: a figure that does not depend on what else the machine is
# doing (wall-clock benches on shared 2-core machines vary by ±30 % from run
# to run), for comparing two builds of the contact and particle passes.
#
#   benches/instructions.sh [BINARY] [SCENE]
#
# Defaults: target/release/gkdem, the reduced mastic GK-Bilinear. Counts
# 20 timed steps plus the bench's 50 warm-up steps on one thread; prints
# the contact pass, the particle pass and their sum per contact update.
# Needs `valgrind` (Debian: apt-get install valgrind).
set -euo pipefail
cd "$(dirname "$0")/.."
BIN="${1:-target/release/gkdem}"
SCENE="${2:-scenarios/paper/mastic/reduced_gk_bilinear.toml}"
command -v valgrind >/dev/null || { echo "valgrind: not installed" >&2; exit 2; }
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
contacts=$(RAYON_NUM_THREADS=1 "$BIN" bench "$SCENE" --backend cpu --steps 1 | awk '/^contacts:/{print $2}')
RAYON_NUM_THREADS=1 valgrind --tool=cachegrind --cache-sim=no \
    --cachegrind-out-file="$tmp/cg.out" "$BIN" bench "$SCENE" --backend cpu --steps 20 >/dev/null 2>&1
python3 - "$tmp/cg.out" "$contacts" <<'P'
import re, sys, collections
per_fn = collections.Counter()
fn = None
for line in open(sys.argv[1]):
    if line.startswith("fn="):
        fn = line[3:].strip()
        continue
    m = re.match(r"^(\d+) (\d+)$", line)
    if m:
        per_fn[fn] += int(m.group(2))
updates = 70 * int(sys.argv[2])  # 50 warm-up + 20 timed steps
contact = sum(v for k, v in per_fn.items() if k.startswith("gkdem::dem::lanes::"))
particle = sum(v for k, v in per_fn.items() if k.startswith("gkdem::dem::cpu::particle_"))
print(f"contact_pass_instructions_per_contact: {contact / updates:.1f}")
print(f"particle_pass_instructions_per_contact: {particle / updates:.1f}")
print(f"instructions_per_contact_update: {(contact + particle) / updates:.1f}")
P
