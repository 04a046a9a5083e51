#!/usr/bin/env bash
# CI for the Python package: a fresh virtual environment, `pip install .` (the
# wheel is built once, by maturin, reusing the root crate's target/ so that the
# dependencies built by `cargo test --release` are not built again), then the
# pytest suite in python/tests/ against the installed package.
set -euo pipefail
cd "$(dirname "$0")/.."
root="$PWD"
command -v python3 >/dev/null || { echo "python3 is not installed" >&2; exit 1; }
venv="$(mktemp -d)/venv"
trap 'rm -rf "$(dirname "$venv")"' EXIT
python3 -m venv "$venv"
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$root/target}"
export PIP_DISABLE_PIP_VERSION_CHECK=1
echo "== .ci/python.sh: pip install . (fresh venv: $venv)"
"$venv/bin/pip" install --quiet .
"$venv/bin/pip" install --quiet pytest numpy pandas pyarrow pettingzoo gymnasium mcap jsonschema
# Foxglove's published JSON schemas, which python/tests/test_mcap.py validates
# run.mcap's /scene against (independently of the copy the library embeds);
# pinned to the version the embedded copy is, so that the two can be compared.
command -v npm >/dev/null || { echo "npm is not installed (needed for @foxglove/schemas)" >&2; exit 1; }
npm install --silent --no-audit --no-fund --prefix "$(dirname "$venv")/npm" @foxglove/schemas@2.1.0 >/dev/null
export FOXGLOVE_SCHEMAS_DIR="$(dirname "$venv")/npm/node_modules/@foxglove/schemas"
# The CLI the tests compare with (already built by `cargo test --release`).
cargo build --release --quiet --bin swarmfind
export SWARMFIND_BIN="$CARGO_TARGET_DIR/release/swarmfind"
echo "== pytest python/tests"
# Run from outside the repository, so that `import swarmfind` is the installed package.
cd "$(dirname "$venv")"
set +e
"$venv/bin/python" -m pytest -q -p no:cacheprovider "$root/python/tests"
rc=$?
set -e
if [ "$rc" -eq 5 ]; then
    echo "pytest collected no tests in python/tests: that is a failure here" >&2
    exit 1
fi
[ "$rc" -eq 0 ] || exit "$rc"
echo "== examples/python/train.py, 3 iterations"
"$venv/bin/python" "$root/examples/python/train.py" --iterations 3 --envs 16
