"""Shared test set-up: where the `horizon` binaries are."""

import os
import pathlib
import shutil

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


def horizon_bin_dir() -> pathlib.Path:
    """HORIZON_BIN_DIR (set by tests/tests/python.rs), else the workspace's target/debug."""
    given = os.environ.get("HORIZON_BIN_DIR")
    return pathlib.Path(given) if given else ROOT / "target" / "debug"


@pytest.fixture(scope="session")
def horizon() -> str:
    """The `horizon` binary; the tests fail (not skip) without it."""
    path = horizon_bin_dir() / "horizon"
    if not path.is_file():
        found = shutil.which("horizon")
        assert found, f"no horizon binary at {path} (build it: cargo build -p horizon-cli) and none on PATH"
        return found
    return str(path)
