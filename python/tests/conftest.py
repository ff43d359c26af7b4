"""Shared fixtures: the CLI binary the package is compared with, and small datasets."""
import os
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


def cli_path() -> str:
    """The release binary built by the root crate (or $IMUBENCH): the reference the
    package must match byte for byte."""
    path = os.environ.get("IMUBENCH") or str(REPO / "target" / "release" / "imubench")
    if not os.path.isfile(path):
        pytest.fail(f"no imubench binary at {path}: run `cargo build --release` or set IMUBENCH")
    return path


def run_cli(*args, check=True):
    return subprocess.run([cli_path(), *map(str, args)], capture_output=True, text=True,
                          check=check)


@pytest.fixture(scope="session")
def cli():
    return run_cli
