"""Shared fixtures: the packaged FMUs under target/fmu (scripts/package builds them)."""

from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
FMU_DIR = REPO / "target" / "fmu"


def fmu(name: str) -> Path:
    path = FMU_DIR / f"{name}.fmu"
    if not path.exists():
        pytest.fail(f"{path} is missing: run scripts/package first (scripts/test does)")
    return path
