#!/usr/bin/env bash
# Carry unfinished long runs from one session to the next.
#
# A session's work tree is laid anew for the next session, so out/ is lost;
# the machine itself may be handed on as it was (not guaranteed). A run
# folder resumes from two files (checkpoint.bin, which holds the damage map
# at the peak too, and scene.resolved.toml, which it is bound to: `gkdem resume` rebuilds the CSV, plots and MCAP from
# the checkpoint's samples; VTK snapshots written before the checkpoint are
# not carried), so `save` packs those, gzipped, under CARRY/<case>/ outside
# the work tree, and `restore` unpacks them into out/reproduce/<case>/.
# Checkpoints are generated data (tens of MB): they are never committed.
#
#   scripts/carry.sh save CASE...      pack these cases' run folders (after
#                                      stopping the runs: SIGTERM writes a
#                                      checkpoint)
#   scripts/carry.sh restore [CASE...] unpack (all carried cases by default);
#                                      a run folder that already has a
#                                      checkpoint is left alone
#   scripts/carry.sh drop CASE...      forget a carried case (run finished)
#   scripts/carry.sh list              what is carried, at which step
#
# OUT (default out/reproduce) and CARRY (default /var/tmp/gkdem-carry) can
# be set in the environment. Exit 2 on bad use, 1 when a file is missing.
set -euo pipefail
cd "$(dirname "$0")/.."
OUT="${OUT:-out/reproduce}"
CARRY="${CARRY:-/var/tmp/gkdem-carry}"
FILES=(checkpoint.bin scene.resolved.toml)

usage() {
    sed -n '2,23p' "$0" | sed 's/^# \{0,1\}//' >&2
    exit 2
}

# The step a checkpoint holds, from the folder's summary (when present).
step_of() {
    local s="$1/summary.json"
    if [ -f "$s" ]; then
        python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); print(d.get("steps","?"), "steps, strain", d.get("final_strain","?"))' "$s" 2>/dev/null || echo "?"
    else
        echo "?"
    fi
}

cmd="${1:-}"
[ -n "$cmd" ] || usage
shift
case "$cmd" in
save)
    [ $# -gt 0 ] || usage
    for c in "$@"; do
        src="$OUT/$c"
        for f in "${FILES[@]}"; do
            [ -f "$src/$f" ] || { echo "carry save: $src/$f missing (stop the run with SIGTERM first)" >&2; exit 1; }
        done
        if [ -f "$src/.gkdem.lock" ] && kill -0 "$(cat "$src/.gkdem.lock" 2>/dev/null)" 2>/dev/null; then
            echo "carry save: $src is still running (process $(cat "$src/.gkdem.lock")); stop it with SIGTERM first" >&2
            exit 2
        fi
        dst="$CARRY/$c"
        mkdir -p "$dst"
        cp "$src/scene.resolved.toml" "$dst/"
        gzip -n -6 -c "$src/checkpoint.bin" > "$dst/checkpoint.bin.gz.tmp"
        mv "$dst/checkpoint.bin.gz.tmp" "$dst/checkpoint.bin.gz"
        step_of "$src" > "$dst/where.txt"
        echo "$c: carried ($(du -h "$dst/checkpoint.bin.gz" | cut -f1); $(cat "$dst/where.txt"))"
    done
    ;;
restore)
    if [ $# -eq 0 ]; then
        [ -d "$CARRY" ] || { echo "carry restore: nothing carried ($CARRY missing)"; exit 0; }
        set -- $(ls "$CARRY")
    fi
    for c in "$@"; do
        src="$CARRY/$c"
        [ -f "$src/checkpoint.bin.gz" ] || { echo "carry restore: $src/checkpoint.bin.gz missing" >&2; exit 1; }
        dst="$OUT/$c"
        if [ -f "$dst/checkpoint.bin" ]; then
            echo "$c: $dst already has a checkpoint; left alone"
            continue
        fi
        mkdir -p "$dst"
        cp "$src/scene.resolved.toml" "$dst/"
        # Last: a folder with a checkpoint is resumable, so it comes whole.
        gzip -d -c "$src/checkpoint.bin.gz" > "$dst/checkpoint.bin.tmp"
        mv "$dst/checkpoint.bin.tmp" "$dst/checkpoint.bin"
        echo "$c: restored into $dst ($(cat "$src/where.txt" 2>/dev/null || echo '?')); \`gkdem reproduce $c\` resumes it"
    done
    ;;
drop)
    [ $# -gt 0 ] || usage
    for c in "$@"; do
        rm -rf "${CARRY:?}/$c"
        echo "$c: no longer carried"
    done
    ;;
list)
    [ -d "$CARRY" ] || exit 0
    for d in "$CARRY"/*/; do
        [ -d "$d" ] || continue # no carried case: the glob stays unexpanded
        c="$(basename "$d")"
        echo "$c: $(cat "$d/where.txt" 2>/dev/null || echo '?') ($(du -h "$d/checkpoint.bin.gz" 2>/dev/null | cut -f1))"
    done
    ;;
*)
    usage
    ;;
esac
