#!/usr/bin/env bash
# Instructions per contact update of the CPU stepper, counted by Valgrind's
# callgrind, inclusive of what a pass calls (memcpy included): a figure
# that does not depend on what else the machine is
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
RAYON_NUM_THREADS=1 valgrind --tool=callgrind \
    --callgrind-out-file="$tmp/cl.out" "$BIN" bench "$SCENE" --backend cpu --steps 20 >/dev/null 2>&1
# Inclusive costs: what a pass calls (memcpy, memset, the scalar fallback)
# counts to it. Self costs alone missed a 768-byte memset and two struct
# copies a block (~30 instructions a contact) in an earlier version.
python3 - "$tmp/cl.out" "$contacts" <<'PY'
import re, sys, collections
names, self_cost, called = {}, collections.Counter(), collections.Counter()
fn = cfn = None
after_calls = False
for line in open(sys.argv[1]):
    line = line.rstrip("\n")
    m = re.match(r"^(c?fn)=\((\d+)\)(?: (.*))?$", line)
    if m:
        if m.group(3):
            names[m.group(2)] = m.group(3)
        if m.group(1) == "fn":
            fn = m.group(2)
        else:
            cfn = m.group(2)
        continue
    if line.startswith("calls="):
        after_calls = True
        continue
    parts = line.split()
    if len(parts) < 2 or not re.match(r"^[0-9+*-]", parts[0]):
        continue
    if after_calls:
        after_calls = False
        if names.get(cfn) != names.get(fn):  # a recursive call counts once
            called[fn] += int(parts[-1])
    else:
        self_cost[fn] += int(parts[-1])


def inclusive(wanted):
    return sum(self_cost[f] + called[f] for f, n in names.items() if n in wanted)


updates = 70 * int(sys.argv[2])  # 50 warm-up + 20 timed steps
contact = inclusive({"gkdem::dem::lanes::chunk", "gkdem::dem::lanes::scalar_chunk"})
particle = inclusive({"gkdem::dem::cpu::particle_chunk"})
print(f"contact_pass_instructions_per_contact: {contact / updates:.1f}")
print(f"particle_pass_instructions_per_contact: {particle / updates:.1f}")
print(f"instructions_per_contact_update: {(contact + particle) / updates:.1f}")
PY
