"""Shared fixtures: the repository's scenes and the command-line binary the package is
compared with."""

import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[3]
SCENES = ROOT / "scenes"


@pytest.fixture(scope="session")
def cli() -> pathlib.Path:
    """The `radiosity` binary of this checkout (RADIOSITY_CLI, else target/release, built if
    absent)."""
    given = os.environ.get("RADIOSITY_CLI")
    if given:
        return pathlib.Path(given)
    target = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    binary = target / "release" / "radiosity"
    if not binary.exists():
        subprocess.run(
            ["cargo", "build", "--release", "-p", "radiosity-cli"], cwd=ROOT, check=True
        )
    return binary


@pytest.fixture(scope="session")
def scenes() -> pathlib.Path:
    return SCENES
