"""Shared fixtures: the packaged FMUs under target/fmu (scripts/package builds them)."""

from pathlib import Path

import sys

import pytest

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO / "python"))
from harness_path import find_harness, harness_candidates  # noqa: E402
FMU_DIR = REPO / "target" / "fmu"


def fmu(name: str) -> Path:
    path = FMU_DIR / f"{name}.fmu"
    if not path.exists():
        pytest.fail(f"{path} is missing: run scripts/package first (scripts/test does)")
    return path


def harness_binary() -> Path:
    """The release harness: $HARNESS, else $CARGO_TARGET_DIR/release, else target/release."""
    found = find_harness()
    if found is not None:
        return found
    pytest.fail("the harness binary is missing (looked for "
                + ", ".join(str(c) for c in harness_candidates())
                + "): build it with `cargo build --release -p harness` (scripts/test does)")
