#!/usr/bin/env bash
# Byte-compare every output of two gkdem builds on a fixed set of runs: a
# two-particle study, short specimen runs on the CPU and (if an adapter is
# there) the GPU, and `gkdem specimen --vtk`. Timing fields (wall_s,
# contact_updates_per_s, generation_s, tessellation_s) and those that name
# the build and the clock (source_commit, command_line with the binary's
# path, started_utc, finished_utc) are dropped from the JSON files first, and the wall_s column, wherever it stands, from
# a study's results.csv and results.md; everything else must match byte for
# byte.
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
drop = {"wall_s", "contact_updates_per_s", "generation_s", "tessellation_s", "source_commit", "command_line", "started_utc", "finished_utc"}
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
    # The wall-time column of a study's results.csv and results.md, by name.
    find . -name results.csv -o -name results.md | while read -r f; do
        python3 - "$f" <<'PY'
import csv, io, sys
p = sys.argv[1]
text = open(p).read()
if p.endswith(".csv"):
    rows = list(csv.reader(io.StringIO(text)))
    k = rows[0].index("wall_s") if rows and "wall_s" in rows[0] else None
    out = io.StringIO()
    w = csv.writer(out, lineterminator="\n")
    for r in rows:
        w.writerow(r if k is None or len(r) <= k else r[:k] + r[k + 1:])
    open(p, "w").write(out.getvalue())
else:
    lines, k = [], None
    for l in text.split("\n"):
        cells = l.split(" | ")
        if l.startswith("|") and k is None and " wall_s " in l:
            k = [c.strip(" |") for c in cells].index("wall_s")
        if l.startswith("|") and k is not None and len(cells) > k:
            cells = cells[:k] + cells[k + 1:]
        lines.append(" | ".join(cells))
    open(p, "w").write("\n".join(lines))
PY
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
