"""The result folder (`--out DIR`), as `harness run` treats it (cosim/src/out_dir.rs): the
results are written into a staging folder beside DIR, which then replaces DIR as a whole,
and only if DIR is missing, empty, a result folder carrying the marker `.mrd-aas-run`
with nothing but the files it lists, or a result folder from before the marker (a
summary.json naming its CSVs, and scenario.json). Anything else is refused (exit 2) and
left as it was."""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

MARKER = ".mrd-aas-run"
_LEGACY = ("summary.json", "scenario.json")
_NAMED = 5


class OutDirError(Exception):
    """--out names something a run may not replace."""


def _owned(out: Path) -> set[str] | None:
    def names(obj):
        files = obj.get("files") if isinstance(obj, dict) else None
        vals = list(files.values()) if isinstance(files, dict) else files if isinstance(files, list) else None
        if vals is None or not all(isinstance(v, str) for v in vals):
            return None
        return set(vals)

    def read(name):
        try:
            return json.loads((out / name).read_text(encoding="utf-8"))
        except (OSError, ValueError):
            return None

    if (out / MARKER).is_file():
        s = names(read(MARKER))
        return None if s is None else s | {MARKER}
    s = names(read("summary.json"))
    if s is None:
        return None
    return {f for f in s if f.endswith(".csv")} | set(_LEGACY)


def check_replaceable(out: Path) -> None:
    """Raise OutDirError unless a run may replace `out` with its results."""
    if out.is_symlink():
        raise OutDirError(f"--out {out} is a symbolic link (give the folder it points to), not a folder; nothing was changed")
    if not out.exists():
        return
    if not out.is_dir():
        raise OutDirError(f"--out {out} is a file, not a folder; nothing was changed")
    entries = sorted(os.scandir(out), key=lambda e: e.name)
    if not entries:
        return
    owned = _owned(out)
    foreign = [e for e in entries
               if not e.is_file(follow_symlinks=False) or owned is None or e.name not in owned]
    if not foreign:
        return
    names = [e.name + ("/" if not e.is_file(follow_symlinks=False) else "") for e in foreign[:_NAMED]]
    if len(foreign) > _NAMED:
        names.append(f"and {len(foreign) - _NAMED} more")
    why = ("a result folder of an earlier run that now also holds" if owned is not None else
           "a folder that is not a result folder of the harness (no `.mrd-aas-run` marker) holding")
    raise OutDirError(f"--out {out} is {why} {', '.join(names)}; a run replaces its --out folder as a whole, "
                      "so nothing was run or changed: give a new or empty folder, or move those files away")


def staging_dir(out: Path, what: str) -> Path:
    return out.parent / f".{out.name or 'out'}.{what}-{os.getpid()}"


def write_marker(staged: Path) -> None:
    files = sorted(e.name for e in os.scandir(staged) if e.is_file() and e.name != MARKER)
    (staged / MARKER).write_text(json.dumps({
        "written_by": "python/run_scenario.py (fmpy master)",
        "note": "A result folder of the harness: the next run with --out here replaces it as a whole, "
                "if it holds nothing but these files.",
        "files": files,
    }, indent=2) + "\n", encoding="utf-8")


def replace_dir(staged: Path, out: Path) -> None:
    """Put `staged` in place of `out` (checked again first; the old folder is moved aside
    and removed once the new one is in place, restored if that fails)."""
    check_replaceable(out)
    old = staging_dir(out, "old")
    shutil.rmtree(old, ignore_errors=True)
    had_old = out.exists()
    if had_old:
        os.rename(out, old)
    try:
        os.rename(staged, out)
    except OSError:
        if had_old:
            os.rename(old, out)
        raise
    if had_old:
        shutil.rmtree(old, ignore_errors=True)
