#!/usr/bin/env bash
# The reference diff that every refactor relies on: the same outputs before and after.
#
#   scripts/refdiff.sh make BIN DIR    run BIN over the reference set, outputs into DIR
#   scripts/refdiff.sh diff OLD NEW    compare two such DIRs file by file
#   scripts/refdiff.sh REV             build REV (in a worktree) and the working tree, make both, diff
#
# The reference set: the three paper runs on both backends, collide and the
# Olfati-Saber flock on both backends, a compare, a sweep (ideal, 2 jobs), and
# the reports (`reproduce`, `controllers`, `robustness --subset`,
# `wheeled`, and `falsification --subset` where the binary has it). The diff skips only wall-clock fields (`wall_seconds` in JSON
# and CSV) and the absolute output paths a sweep writes; every other byte must
# match. Exit 0 when the two sets are equal, 1 when they differ.
set -euo pipefail
trap 'echo "refdiff.sh: failed at line $LINENO: $BASH_COMMAND" >&2' ERR
root="$(cd "$(dirname "$0")/.." && pwd)"

make_set() {
    local bin dir
    bin="$(realpath "$1")"
    mkdir -p "$2"
    dir="$(realpath "$2")"
    cd "$root"
    for stem in paper_fig6_7 paper_fig8_9 paper_fig10 collide olfati_saber_flock; do
        for backend in rapier ideal; do
            "$bin" run "scenarios/$stem.toml" --backend "$backend" --out "$dir/run/$stem-$backend" --quiet >/dev/null 2>&1 \
                || echo "note: run $stem $backend exited $?" >&2
        done
    done
    "$bin" compare scenarios/paper_fig8_9.toml --duration 300 --out "$dir/compare" --quiet >/dev/null
    "$bin" sweep scenarios/sweep_fig8_9.toml --backend ideal --jobs 2 --out "$dir/sweep" --quiet >/dev/null
    # The reports: each writes where it is told; the two that rewrite a section
    # of a committed document start from the committed one.
    "$bin" reproduce --out "$dir/reports/reproduction" --report "$dir/reports/REPRODUCTION.md" --quiet >/dev/null
    "$bin" controllers --out "$dir/reports/CONTROLLERS.md" --quiet >/dev/null
    local doc
    for doc in ROBUSTNESS.md WHEELED.md; do
        if [ -f "docs/reports/$doc" ]; then cp "docs/reports/$doc" "$dir/reports/$doc"; else cp "docs/$doc" "$dir/reports/$doc"; fi
    done
    "$bin" robustness --report "$dir/reports/ROBUSTNESS.md" --subset --quiet >/dev/null
    "$bin" wheeled --doc "$dir/reports/WHEELED.md" --quiet >/dev/null
    if "$bin" falsification --help >/dev/null 2>&1; then
        "$bin" falsification --report "$dir/reports/FALSIFICATION.md" --subset --jobs 2 --quiet >/dev/null
    fi
}

case "${1:-}" in
    make)
        [ $# -eq 3 ] || { echo "usage: $0 make BIN DIR" >&2; exit 2; }
        make_set "$2" "$3"
        ;;
    diff)
        [ $# -eq 3 ] || { echo "usage: $0 diff OLD NEW" >&2; exit 2; }
        python3 "$root/scripts/refdiff_compare.py" "$2" "$3"
        ;;
    ""|-h|--help)
        sed -n '2,13p' "$0" | sed 's/^# \{0,1\}//'
        ;;
    *)
        rev="$1"
        work="$(mktemp -d)"
        git -C "$root" worktree add --detach "$work/tree" "$rev" >/dev/null
        trap 'git -C "$root" worktree remove --force "$work/tree"' EXIT
        (cd "$work/tree" && cargo build --release --quiet)
        (cd "$root" && cargo build --release --quiet)
        make_set "$work/tree/target/release/swarmfind" "$work/old"
        make_set "$root/target/release/swarmfind" "$work/new"
        python3 "$root/scripts/refdiff_compare.py" "$work/old" "$work/new"
        ;;
esac
