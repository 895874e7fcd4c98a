"""Shared fixtures: the repository's bundled data, the shared BROAD trials, the CLI binary."""

import os
import shutil
from pathlib import Path

import pytest

import orient

REPO = Path(__file__).resolve().parents[3]
EXCERPT = REPO / "data" / "broad_excerpt" / "01_undisturbed_slow_rotation_A_25-85s.csv"
SHARED = Path(os.environ.get("ORIENT_SHARED_DATA", REPO.parent / "shared" / "data"))
TRIAL06 = SHARED / "broad" / "06_undisturbed_fast_rotation_A.csv"
CAL_EXAMPLE = REPO / "crates" / "orient-io" / "examples" / "calibration.toml"


def cli_binary():
    """The `orient` binary: $ORIENT_BIN, else the one `cargo test` / `cargo build` left."""
    env = os.environ.get("ORIENT_BIN")
    if env:
        return env
    for p in (REPO / "target" / "release" / "orient", REPO / "target" / "debug" / "orient"):
        if p.exists():
            return str(p)
    return shutil.which("orient")


@pytest.fixture(scope="session")
def excerpt():
    return orient.read_log(EXCERPT)


@pytest.fixture(scope="session")
def trial06():
    if not TRIAL06.exists():
        pytest.skip(f"skipping: {TRIAL06} not found (the shared BROAD data)")
    return TRIAL06


@pytest.fixture(scope="session")
def cli():
    b = cli_binary()
    if b is None:
        pytest.skip("skipping: no `orient` binary (build it with cargo build, or set ORIENT_BIN)")
    return b
