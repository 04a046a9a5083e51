#!/usr/bin/env bash
# The replay page in a real headless Chromium (Debian's `chromium`, driven by
# playwright-core from crates/swarmfind-cli/tests/browser/). Installs what it needs, runs a paper scenario
# and a 10,000-robot swarm, writes their replay.html, and runs crates/swarmfind-cli/tests/browser/replay.test.mjs.
# Exits non-zero on any failure, and loudly if Chromium cannot be had: it never passes
# without having run the browser.
set -euo pipefail
cd "$(dirname "$0")/.."

CHROMIUM=${CHROMIUM:-/usr/bin/chromium}
loud() {
    echo "################################################################" >&2
    echo "# browser.sh: FAILED: $*" >&2
    echo "# The replay page was NOT tested in a browser." >&2
    echo "################################################################" >&2
    exit 1
}

if [ ! -x "$CHROMIUM" ]; then
    echo "browser.sh: $CHROMIUM missing; installing Debian's chromium with apt-get"
    if ! { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null; }; then
        loud "cannot install chromium with apt-get (are we root, is the Debian archive reachable?)"
    fi
fi
[ -x "$CHROMIUM" ] || loud "$CHROMIUM is still missing after apt-get install chromium"
"$CHROMIUM" --version 2>/dev/null || loud "$CHROMIUM does not run"
command -v node >/dev/null || loud "node is not installed"
command -v npm >/dev/null || loud "npm is not installed"

(cd crates/swarmfind-cli/tests/browser && npm ci --no-audit --no-fund --loglevel=error) || loud "npm ci in crates/swarmfind-cli/tests/browser failed"

cargo build --release --bin swarmfind
BIN="${CARGO_TARGET_DIR:-target}/release/swarmfind"
[ -x "$BIN" ] || BIN="$(pwd)/$BIN"

WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT

# a paper run (7 robots, two obstacles)
"$BIN" run scenarios/paper_fig10.toml --backend ideal --duration 600 --out "$WORK/fig10" --quiet --replay

# the same run on unicycle robots: a heading mark on each
sed 's/^\[robot\]$/[robot]\nmodel = "unicycle"/' scenarios/paper_fig10.toml > "$WORK/fig10_unicycle.toml"
"$BIN" run "$WORK/fig10_unicycle.toml" --backend ideal --duration 600 --out "$WORK/fig10u" --quiet --replay

# ten thousand robots: the page must still play smoothly
cat > "$WORK/big.toml" <<'TOML'
name = "Ten thousand robots on a grid"
duration = 20.0
dt = 0.05
record_every = 1.0
[[robot_groups]]
kind = "grid"
origin = [0.0, 0.0]
spacing = 19.0
rows = 100
cols = 100
[[obstacles]]
shape = "circle"
center = [950.0, 2300.0]
radius = 40.0
[[obstacles]]
shape = "box"
center = [2200.0, 900.0]
half_extents = [60.0, 20.0]
angle = 0.6
[[obstacles]]
shape = "polygon"
points = [[-200.0, 500.0], [-120.0, 460.0], [-150.0, 580.0]]
[target]
kind = "linear"
p0 = [950.0, 2600.0]
velocity = [0.5, -0.3]
TOML
"$BIN" run "$WORK/big.toml" --backend ideal --out "$WORK/big" --quiet --replay

cd crates/swarmfind-cli/tests/browser
REPLAY_DIRS="$WORK/fig10:$WORK/fig10u:$WORK/big" CHROMIUM="$CHROMIUM" node --test replay.test.mjs
echo "browser.sh: replay page tested in $("$CHROMIUM" --version 2>/dev/null)"
