"""Where the release `harness` binary is: $HARNESS, else $CARGO_TARGET_DIR/release, else
target/release of this checkout. Shared by python/sweep_dask.py and the Python tests."""

from __future__ import annotations

import os
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def harness_candidates(explicit: str | None = None) -> list[Path]:
    """The places looked at, in order (`explicit` first when given)."""
    cands = [Path(explicit)] if explicit else []
    if os.environ.get("HARNESS"):
        cands.append(Path(os.environ["HARNESS"]))
    if os.environ.get("CARGO_TARGET_DIR"):
        cands.append(Path(os.environ["CARGO_TARGET_DIR"]) / "release" / "harness")
    cands.append(REPO / "target" / "release" / "harness")
    return cands


def find_harness(explicit: str | None = None) -> Path | None:
    """The first candidate that is a file, or None."""
    return next((c for c in harness_candidates(explicit) if c.is_file()), None)
