"""Shared fixtures: the repository's scenarios and the CLI binary to compare with."""

import csv
import os
import pathlib
import shutil
import subprocess

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]
SCENARIOS = REPO / "scenarios"


def scenario(name: str) -> str:
    return str(SCENARIOS / name)


@pytest.fixture(scope="session")
def cli() -> str:
    """The swarmfind binary: $SWARMFIND_BIN, else target/release/swarmfind (built if missing)."""
    path = os.environ.get("SWARMFIND_BIN")
    if path:
        return path
    target = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    binary = target / "release" / "swarmfind"
    if not binary.exists():
        if shutil.which("cargo") is None:
            pytest.skip("no swarmfind binary and no cargo to build it")
        subprocess.run(["cargo", "build", "--release", "--bin", "swarmfind"], cwd=REPO, check=True)
    return str(binary)


def run_cli(cli: str, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([cli, *args], capture_output=True, text=True, cwd=REPO)


def read_columns(path) -> dict:
    """A CSV as columns of strings (compared exactly, or parsed with float())."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    return {h: [r[k] for r in body] for k, h in enumerate(header)}
