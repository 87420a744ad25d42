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


def harness_binary() -> Path:
    """The release harness: $HARNESS, else $CARGO_TARGET_DIR/release, else target/release."""
    import os

    candidates = []
    if os.environ.get("HARNESS"):
        candidates.append(Path(os.environ["HARNESS"]))
    if os.environ.get("CARGO_TARGET_DIR"):
        candidates.append(Path(os.environ["CARGO_TARGET_DIR"]) / "release" / "harness")
    candidates.append(REPO / "target" / "release" / "harness")
    for c in candidates:
        if c.is_file():
            return c
    pytest.fail("the harness binary is missing (looked for "
                + ", ".join(str(c) for c in candidates)
                + "): build it with `cargo build --release -p harness` (scripts/test does)")
