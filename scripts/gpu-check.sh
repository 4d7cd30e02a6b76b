#!/usr/bin/env bash
# One command for an NVIDIA H100/H200 machine without network: build (or
# use the binaries carried along), run the GPU-vs-CPU tests on the real GPU,
# benchmark the reduced and full mastic GK-Bilinear scenes on GPU f32, GPU
# f64 and the CPU, and print a table. Under 8 minutes in all.
#
#   scripts/gpu-check.sh --prepare  # here: stripped release binaries into gpu-bundle/
#   scripts/gpu-check.sh            # there: results also in $OUT (or out/gpu-check)
#
# The device machine has no network, so it cannot fetch crates: prepare the
# bundle here and carry `gpu-bundle` (about 30 MiB, git-ignored) with the run.
#
# Vulkan comes from the NVIDIA driver (its ICD json); if the Vulkan loader
# (libvulkan.so.1) is missing, Debian packages under shared/debs/ are
# unpacked locally and put on LD_LIBRARY_PATH.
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
log() { echo "== $*" | tee -a "$OUT/gpu-check.log"; }
start=$(date +%s)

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
if [ -x "$BIN" ]; then
    log "using the carried bundle"
    ( cd . && GKDEM_REQUIRE_GPU=1 gpu-bundle/gpu-tests --nocapture 2>&1 ) | tee "$OUT/gpu-tests.txt" \
        | grep -E 'kernel:|f32:|f64:|mixture|test result|FAILED'
    [ -x gpu-bundle/backend-tests ] && gpu-bundle/backend-tests --nocapture 2>&1 | tee "$OUT/backend-tests.txt" \
        | grep -E 'gpu f|cpu f|test result|FAILED'
elif command -v cargo >/dev/null && cargo build --release --offline --locked 2>>"$OUT/gpu-check.log"; then
    BIN=target/release/gkdem
    log "built in release ($(( $(date +%s) - start )) s)"
    cargo test --release --offline --locked --test gpu --test backends -- --nocapture 2>&1 | tee "$OUT/gpu-tests.txt" \
        | grep -E 'kernel:|f32:|f64:|mixture|gpu f|cpu f|test result|FAILED'
else
    log "no bundle and no offline build: run 'scripts/gpu-check.sh --prepare' here and carry gpu-bundle"; exit 1
fi

"$BIN" info | tee "$OUT/info.txt"
printf '| scene | backend | precision | contacts | contact_updates_per_s |\n|---|---|---|---:|---:|\n' > "$OUT/bench.md"
for scene in scenarios/paper/mastic/reduced_gk_bilinear.toml scenarios/paper/mastic/full_gk_bilinear.toml; do
    for cfg in "gpu f32 3000" "gpu f64 1000" "cpu f32 100"; do
        set -- $cfg
        res=$(timeout 150 "$BIN" bench "$scene" --backend "$1" --precision "$2" --steps "$3" 2>/dev/null)
        cu=$(echo "$res" | awk '/^contact_updates_per_s:/ {print $2}')
        nc=$(echo "$res" | awk '/^contacts:/ {print $2}')
        prec=$2; [ "$1" = cpu ] && prec=f64
        echo "| $(basename "$scene" .toml) | $1 | $prec | ${nc:-?} | ${cu:-failed} |" | tee -a "$OUT/bench.md"
    done
done
log "done in $(( $(date +%s) - start )) s"
cat "$OUT/bench.md"
