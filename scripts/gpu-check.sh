#!/usr/bin/env bash
# One short, bounded run on a real GPU machine (an NVIDIA H100/H200 without
# network): the GPU-vs-CPU tests on the hardware adapter, throughput against
# contact count, a real-run wall time, and the CPU-vs-GPU cross-check at the
# paper's loading rate, all in one small result file.
#
#   scripts/gpu-check.sh --prepare   # here: stripped release binaries into gpu-bundle/
#   scripts/gpu-check.sh             # there: $OUT/gpu-check.md (or out/gpu-check/)
#
# Guards: it refuses to report (exit 3) when the adapter is not a hardware
# GPU (lavapipe satisfies GKDEM_REQUIRE_GPU=1, but its numbers mean
# nothing); every step has its own timeout; the whole script stops starting
# new steps once its budget is spent ($GKDEM_CHECK_BUDGET_S, default 360 s —
# a 15-minute device budget leaves room for the machine's start and one
# rerun). What is not measured is written as such, never left blank.
#
# The device machine has no network, so it cannot fetch crates: prepare the
# bundle here and carry `gpu-bundle` (about 30 MiB, git-ignored) with the run.
# Vulkan comes from the NVIDIA driver (its ICD json); if the Vulkan loader
# (libvulkan.so.1) is missing, Debian packages under shared/debs/ are
# unpacked locally and put on LD_LIBRARY_PATH.
#
# Every GPU figure at f32, mixed and f64. Per-pass GPU timestamps come from
# the GPU benches (GKDEM_GPU_TIMESTAMPS=1; "not measured" where the adapter
# lacks them).
set -uo pipefail
cd "$(dirname "$0")/.."
if [ "${1:-}" = "--prepare" ]; then
    export CARGO_PROFILE_RELEASE_DEBUG=0 CARGO_PROFILE_RELEASE_STRIP=true
    cargo build --release --locked || exit 1
    test_bin=$(cargo test --release --locked --test gpu --no-run --message-format=json 2>/dev/null \
        | grep -o '"executable":"[^"]*"' | tail -1 | cut -d'"' -f4)
    backend_bin=$(cargo test --release --locked --test backends --no-run --message-format=json 2>/dev/null \
        | grep -o '"executable":"[^"]*"' | tail -1 | cut -d'"' -f4)
    mkdir -p gpu-bundle
    cp target/release/gkdem gpu-bundle/gkdem
    [ -n "$test_bin" ] && cp "$test_bin" gpu-bundle/gpu-tests
    [ -n "$backend_bin" ] && cp "$backend_bin" gpu-bundle/backend-tests
    ls -la gpu-bundle
    echo "carry: gpu-bundle"
    exit 0
fi
OUT="${OUT:-out/gpu-check}"
mkdir -p "$OUT"
RES="$OUT/gpu-check.md"
start=$(date +%s)
BUDGET="${GKDEM_CHECK_BUDGET_S:-360}"
log() { echo "== $*" | tee -a "$OUT/gpu-check.log"; }
left() { echo $(( start + BUDGET - $(date +%s) )); }
# step LIMIT_S CMD…: run CMD with a timeout of LIMIT_S, cut to what the
# budget has left; refuse to start with under 15 s left.
step() {
    local limit=$1; shift
    local l; l=$(left)
    if [ "$l" -lt 15 ]; then
        log "budget spent: skipped: $*"
        return 124
    fi
    [ "$limit" -gt $(( l - 5 )) ] && limit=$(( l - 5 ))
    timeout "$limit" "$@"
}

if ! ldconfig -p 2>/dev/null | grep -q 'libvulkan.so.1'; then
    for deb in shared/debs/libvulkan1_*.deb; do
        [ -f "$deb" ] || continue
        log "unpacking $deb (no Vulkan loader on this machine)"
        dpkg-deb -x "$deb" "$OUT/vulkan-root"
    done
    export LD_LIBRARY_PATH="$PWD/$OUT/vulkan-root/usr/lib/x86_64-linux-gnu:${LD_LIBRARY_PATH:-}"
fi
export GKDEM_REQUIRE_GPU=1
export GKDEM_ROOT="$PWD"
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-$(mktemp -d)}"

BIN=gpu-bundle/gkdem
if [ ! -x "$BIN" ]; then
    if command -v cargo >/dev/null && step 240 cargo build --release --offline --locked 2>>"$OUT/gpu-check.log"; then
        BIN=target/release/gkdem
        log "built in release ($(( $(date +%s) - start )) s)"
    else
        log "no bundle and no offline build: run 'scripts/gpu-check.sh --prepare' here and carry gpu-bundle"
        exit 1
    fi
fi

# The adapter first: a software one ends the check before any figure.
step 30 "$BIN" info > "$OUT/info.txt" 2>&1
command -v nvidia-smi >/dev/null && step 20 nvidia-smi > "$OUT/nvidia-smi.txt" 2>&1
HW='— [A-Za-z0-9]+ (DiscreteGpu|IntegratedGpu|VirtualGpu) '
if ! grep -qE "$HW" "$OUT/info.txt"; then
    if [ "${GKDEM_CHECK_ALLOW_SOFTWARE:-0}" != 1 ]; then
        log "no hardware GPU adapter (gkdem info below): refusing to report GPU figures"
        cat "$OUT/info.txt"
        exit 3
    fi
    # Only to try the script's own plumbing on a software adapter.
    HW='— [A-Za-z0-9]+ Cpu '
    log "GKDEM_CHECK_ALLOW_SOFTWARE=1: a software adapter; the figures below mean nothing"
fi
adapter=$(grep -E "$HW" "$OUT/info.txt" | head -1)
{
    echo "# gkdem GPU check — $(date -u +%FT%TZ)"
    echo
    echo "- adapter: $adapter"
    echo "- gpu: $(head -12 "$OUT/nvidia-smi.txt" 2>/dev/null | grep -E 'NVIDIA|MiB' | tr -s ' ' | head -2 | tr '\n' ' ')"
    echo "- cpu: $(grep -m1 'CPU reference' "$OUT/info.txt")"
    echo
} > "$RES"

# 1. The GPU-vs-CPU tests on this adapter.
if [ -x gpu-bundle/gpu-tests ]; then
    step 120 gpu-bundle/gpu-tests --nocapture > "$OUT/gpu-tests.txt" 2>&1
    echo "- gpu tests: $(grep -E 'test result' "$OUT/gpu-tests.txt" | tail -1)" >> "$RES"
    if [ -x gpu-bundle/backend-tests ]; then
        step 90 gpu-bundle/backend-tests --nocapture > "$OUT/backend-tests.txt" 2>&1
        echo "- backend tests: $(grep -E 'test result' "$OUT/backend-tests.txt" | tail -1)" >> "$RES"
    fi
elif [ "$BIN" = target/release/gkdem ]; then
    step 180 cargo test --release --offline --locked --test gpu --test backends -- --nocapture \
        > "$OUT/gpu-tests.txt" 2>&1
    echo "- gpu + backend tests: $(grep -E 'test result' "$OUT/gpu-tests.txt" | tr '\n' ' ')" >> "$RES"
fi

# 2. Throughput against contact count: the reduced mastic at four
# thicknesses (6.25 mm is the paper's reduced specimen, 50 mm the full one).
REDUCED=scenarios/paper/mastic/reduced_gk_bilinear.toml
printf '\n| thickness | contacts | gpu f32 | gpu mixed | gpu f64 | cpu f64 |\n|---:|---:|---:|---:|---:|---:|\n' >> "$RES"
for t in 6.25 12.5 25 50; do
    row="| $t mm |"
    nc=""
    for cfg in "gpu f32 2000" "gpu mixed 1500" "gpu f64 600" "cpu f32 60"; do
        set -- $cfg
        r=$(GKDEM_GPU_TIMESTAMPS=1 step 60 "$BIN" bench "$REDUCED" --backend "$1" --precision "$2" --steps "$3" \
            --set "specimen.thickness=\"$t mm\"" 2>/dev/null)
        [ -z "$nc" ] && nc=$(echo "$r" | awk '/^contacts:/ {print $2}')
        pt=$(echo "$r" | sed -n 's/^pass_times_per_step: //p')
        [ "$1" = gpu ] && echo "- $t mm, gpu $2: ${pt:-pass times not measured}" >> "$OUT/pass_times.txt"
        # The traffic model's bound and its L2 estimate, to set the
        # measured rate against (README "GPU").
        bt=$(echo "$r" | sed -n 's/^bytes_per_contact_step: //p')
        l2=$(echo "$r" | sed -n 's/^if_particle_records_stay_in_l2: //p')
        [ "$1" = gpu ] && echo "- $t mm, gpu $2: ${bt:-?} B per contact-step (bound); if the particle records stay in L2: ${l2:-not printed}" >> "$OUT/traffic.txt"
        cu=$(echo "$r" | awk '/^contact_updates_per_s:/ {print $2}')
        row="$row ${cu:-not measured} |"
    done
    echo "| $t mm | ${nc:-?} |${row#| $t mm |}" >> "$RES"
done

if [ -f "$OUT/traffic.txt" ]; then
    printf '\nTraffic model (bytes a step moves per contact, from the bound buffers):\n\n' >> "$RES"
    cat "$OUT/traffic.txt" >> "$RES"
fi

if [ -f "$OUT/pass_times.txt" ]; then
    printf '\nPer-pass device time per step (GPU timestamps, each dispatch in its own pass):\n\n' >> "$RES"
    cat "$OUT/pass_times.txt" >> "$RES"
fi

# 3. A real run (samples, watchdog, outputs) of the full mastic: wall time
# per 1e5 steps, from 2e4 steps at the paper's rate (strain 3.77e-9 a step).
FULL=scenarios/paper/mastic/full_gk_bilinear.toml
t0=$(date +%s.%N)
if step 150 "$BIN" run "$FULL" --backend gpu --precision mixed --quiet --out "$OUT/full_run" \
    --set time.end_strain=7.54e-5 > "$OUT/full_run.txt" 2>&1; then
    t1=$(date +%s.%N)
    echo "- full mastic real run, gpu mixed: $(python3 -c "print('%.1f s per 1e5 steps' % (($t1 - $t0) * 5))") (2e4 steps, including the specimen load)" >> "$RES"
else
    echo "- full mastic real run: not measured (failed or out of budget; $OUT/full_run.txt)" >> "$RES"
fi

# 4. CPU against GPU at the paper's rate: the reduced mastic, 2e4 steps
# from rest, the stress curves compared sample by sample.
for b in "cpu f32" "gpu f64" "gpu mixed" "gpu f32"; do
    set -- $b
    step 120 "$BIN" run "$REDUCED" --backend "$1" --precision "$2" --quiet \
        --out "$OUT/rate_$1_$2" --set time.end_strain=7.54e-5 > /dev/null 2>&1
done
python3 - "$OUT" >> "$RES" <<'EOF'
import csv, sys, os
out = sys.argv[1]
def curve(d):
    p = os.path.join(out, d, "stress_strain.csv")
    if not os.path.exists(p):
        return None
    r = csv.DictReader(open(p))
    return [float(x["stress_gross_pa"]) for x in r]
ref = curve("rate_cpu_f32")
for d in ("rate_gpu_f64", "rate_gpu_mixed", "rate_gpu_f32"):
    c = curve(d)
    if ref is None or c is None or len(c) != len(ref):
        print(f"- cross-check at 8e-4 m/s, {d[5:]}: not measured")
        continue
    peak = max(abs(x) for x in ref) or 1.0
    err = max(abs(a - b) for a, b in zip(c, ref)) / peak
    print(f"- cross-check at 8e-4 m/s (2e4 steps), {d[5:].replace('_', ' ')} vs cpu f64: max |Δσ|/σ_peak = {err:.2e} over {len(ref)} samples")
EOF
# 5. The lab tests (issue 37): the tiny SCB on each precision against the
# CPU (peak, FI), and the full-size SCB's rate on the device, so its wall
# time at T 393's rate can be stated.
TINY=scenarios/verify/scb_tiny_fixtures.toml
for b in "cpu f64" "gpu f64" "gpu mixed" "gpu f32"; do
    set -- $b
    step 60 "$BIN" run "$TINY" --backend "$1" --precision "$2" --quiet \
        --out "$OUT/lab_$1_$2" > /dev/null 2>&1
done
python3 - "$OUT" >> "$RES" <<'EOF'
import json, sys, os
out = sys.argv[1]
def s(d):
    p = os.path.join(out, d, "summary.json")
    return json.load(open(p)) if os.path.exists(p) else None
ref = s("lab_cpu_f64")
for d in ("lab_gpu_f64", "lab_gpu_mixed", "lab_gpu_f32"):
    g = s(d)
    if ref is None or g is None:
        print(f"- tiny SCB, {d[4:]}: not measured")
        continue
    fi = lambda x: x["index"].get("value", float("nan"))
    print(f"- tiny SCB, {d[4:].replace('_', ' ')} vs cpu f64: peak {g['peak_load_n']:.2f} / {ref['peak_load_n']:.2f} N, "
          f"FI {fi(g):.4f} / {fi(ref):.4f}, {g['steps']} steps in {g['wall_s']:.1f} s")
EOF
r=$(step 120 "$BIN" bench scenarios/lab/scb_case4_full.toml --backend gpu --precision mixed --steps 400 2>/dev/null)
cu=$(echo "$r" | awk '/^contact_updates_per_s:/ {print $2}')
nc=$(echo "$r" | awk '/^contacts:/ {print $2}')
if [ -n "$cu" ] && [ -n "$nc" ]; then
    echo "- full-size SCB (scb_case4_full), gpu mixed: $cu contact updates/s over $nc contacts: $(python3 -c "print('%.1f h for its 3.64e7 steps' % (3.636e7 * $nc / $cu / 3600))")" >> "$RES"
else
    echo "- full-size SCB rate: not measured" >> "$RES"
fi
log "done in $(( $(date +%s) - start )) s (budget $BUDGET s)"
echo "- check wall time: $(( $(date +%s) - start )) s of a $BUDGET s budget" >> "$RES"
cat "$RES"
