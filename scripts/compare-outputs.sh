#!/usr/bin/env bash
# Byte-compare every output of two gkdem builds on a fixed set of runs: a
# two-particle study, short specimen runs on the CPU and (if an adapter is
# there) the GPU, and `gkdem specimen --vtk`. Timing fields (wall_s,
# contact_updates_per_s, generation_s, tessellation_s) are dropped from the
# JSON files first, and the wall_s column from results.csv; everything
# else must match byte for byte.
#
#   scripts/compare-outputs.sh OLD_GKDEM NEW_GKDEM
set -euo pipefail
old=$(realpath "$1"); new=$(realpath "$2")
root=$(cd "$(dirname "$0")/.." && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
small=(--set 'specimen.width="12 mm"' --set 'specimen.height="16 mm"'
       --set 'specimen.notch_depth="2 mm"' --set 'specimen.notch_height="2 mm"'
       --set 'loading.velocity="0.5 m/s"' --set time.min_steps=1)
runs() {
    local bin=$1 dir=$2
    mkdir -p "$dir" && cd "$dir"
    "$bin" study --quiet --out study "$root/scenarios/paper/two_particle/fig06_velocity.toml" >/dev/null
    "$bin" run --quiet --out two_particle "$root/scenarios/paper/two_particle/gk_brittle.toml"
    "$bin" run --quiet --backend cpu --out cpu "$root/scenarios/paper/mastic/reduced_gk_bilinear.toml" \
        "${small[@]}" --set time.end_strain=0.01
    if "$bin" info 2>/dev/null | grep -q "^  f64: "; then
        "$bin" run --quiet --backend gpu --out gpu "$root/scenarios/paper/mastic/reduced_gk_bilinear.toml" \
            "${small[@]}" --set time.end_strain=0.004
    fi
    "$bin" specimen --vtk --out specimen "$root/scenarios/studies/small_notched_gk_bilinear.toml" >/dev/null
    "$bin" specimen --out mixture "$root/scenarios/paper/mixture/case1_gk_brittle_brm.toml" >/dev/null
    find . -name '*.json' | while read -r f; do
        python3 - "$f" <<'PY'
import json, sys
p = sys.argv[1]
drop = {"wall_s", "contact_updates_per_s", "generation_s", "tessellation_s"}
def clean(v):
    if isinstance(v, dict):
        return {k: clean(x) for k, x in v.items() if k not in drop}
    if isinstance(v, list):
        return [clean(x) for x in v]
    return v
v = clean(json.load(open(p)))
json.dump(v, open(p, "w"), indent=1, sort_keys=True)
PY
    done
    # The wall-time column of a study's results.csv.
    find . -name results.csv | while read -r f; do
        awk -F, 'NR == 1 && $NF == "wall_s" {drop = 1} {if (drop) NF--; print}' OFS=, "$f" > "$f.x" && mv "$f.x" "$f"
    done
    rm -rf out/cache
}
(runs "$old" "$work/old")
(runs "$new" "$work/new")
n=$(cd "$work/old" && find . -type f ! -name '.gkdem.lock' | wc -l)
if diff -r -x .gkdem.lock "$work/old" "$work/new" >/dev/null; then
    echo "identical: $n files"
else
    diff -rq -x .gkdem.lock "$work/old" "$work/new" | head -20
    exit 1
fi
