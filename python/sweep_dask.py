#!/usr/bin/env python3
"""Run a sweep file on a Dask cluster: each chunk of points is a task that runs the harness
on a worker (`harness sweep FILE --points I,J,..`: one process plans the sweep and unpacks
the FMUs once per chunk), the records come back to the client, and the
harness assembles the same results.csv as `harness sweep FILE` (byte for byte: the plan,
the random draws and every cell's text come from the harness, never from Python).

    python/sweep_dask.py studies/smoke.json --out out/smoke --workers 2
    python/sweep_dask.py studies/smoke.json --out out/smoke --scheduler tcp://host:8786

Files on the workers (see studies/README.md):
  * shared path (default): the harness binary, the sweep file, the base scenario and the
    FMUs are at the same absolute paths on every worker (a LocalCluster, or a shared file
    system such as NFS on a cluster).
  * --ship: the client sends them (broadcast once per worker, cached in the worker's temp
    folder by content hash); workers need only Python, Dask and a compatible OS/CPU.

Resumable like the Rust path: points with a record in OUT/points are not run again.
Exit codes: those of `harness sweep` (0 all ok, 2 bad input, 3 some points failed, 1 the
results could not be written).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import harness_path


def find_harness(explicit: str | None) -> Path:
    found = harness_path.find_harness(explicit)
    if found is not None:
        return found.resolve()
    sys.exit("sweep_dask: the harness binary is missing (looked for "
             + ", ".join(map(str, harness_path.harness_candidates(explicit)))
             + "); build it with `cargo build --release -p harness`")


def make_bundle(harness: Path, files: list[str]) -> dict:
    """The harness and the study's files, by path relative to their common folder."""
    root = Path(os.path.commonpath([str(Path(f).parent) for f in files]))
    content = {str(Path(f).relative_to(root)): Path(f).read_bytes() for f in files}
    content["__harness__"] = harness.read_bytes()
    h = hashlib.sha256()
    for k in sorted(content):
        h.update(k.encode() + b"\0" + hashlib.sha256(content[k]).digest())
    return {"id": h.hexdigest()[:16], "files": content}


def unpack_bundle(bundle: dict) -> Path:
    """Write a bundle once per worker machine (a finished folder is renamed into place)."""
    dest = Path(tempfile.gettempdir()) / f"sweep-dask-{bundle['id']}"
    if dest.is_dir():
        return dest
    tmp = Path(tempfile.mkdtemp(prefix=f".sweep-dask-{bundle['id']}-"))
    for rel, data in bundle["files"].items():
        p = tmp / ("bin/harness" if rel == "__harness__" else rel)
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_bytes(data)
    (tmp / "bin/harness").chmod(0o755)
    try:
        os.rename(tmp, dest)
    except OSError:  # another task on this machine was first
        shutil.rmtree(tmp, ignore_errors=True)
    return dest


def run_points(indices: list[int], harness: str, sweep_file: str, bundle=None,
               sweep_rel: str | None = None) -> tuple[list[str], str | None]:
    """On a worker: run a chunk of points with one harness process (it plans the sweep and
    unpacks the FMUs once for the chunk, not once per point). Returns the records (JSON
    texts) the harness wrote and, if it stopped before writing them all, why."""
    if bundle is not None:
        root = unpack_bundle(bundle)
        harness = str(root / "bin" / "harness")
        sweep_file = str(root / sweep_rel)
    with tempfile.TemporaryDirectory(prefix="sweep-points-") as out:
        p = subprocess.run([harness, "sweep", sweep_file, "--out", out,
                            "--points", ",".join(str(i) for i in indices),
                            "--jobs", "1", "--quiet"], capture_output=True, text=True)
        recs = [Path(out) / "points" / f"{i}.json" for i in indices]
        texts = [r.read_text() for r in recs if r.exists()]
        # Exit 3: points failed; their records say why and are results like any other.
        why = None
        if p.returncode not in (0, 3) or len(texts) != len(indices):
            missing = [i for i, r in zip(indices, recs) if not r.exists()]
            why = f"points {missing}: harness exited {p.returncode}: {p.stderr.strip()}"
        return texts, why


def run_point(index: int, harness: str, sweep_file: str, bundle=None, sweep_rel: str | None = None) -> str:
    """On a worker: run one point with the harness, return its record (JSON text)."""
    texts, why = run_points([index], harness, sweep_file, bundle, sweep_rel)
    if why is not None:
        raise RuntimeError(why)
    return texts[0]


def chunks(todo: list[int], workers: int, size: int | None = None) -> list[list[int]]:
    """Consecutive chunks of `todo`: `size` points each, or by default about four chunks per
    worker (so a slow chunk does not leave the others idle) of at most 16 points."""
    if size is None:
        size = max(1, min(16, len(todo) // (4 * max(1, workers))))
    return [todo[k:k + size] for k in range(0, len(todo), size)]


def write_atomic(path: Path, text: str) -> None:
    tmp = path.parent / f".{path.name}.tmp-{os.getpid()}"
    tmp.write_text(text)
    os.replace(tmp, path)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("file", type=Path, help="the sweep file")
    ap.add_argument("--out", type=Path, required=True, help="output folder (resumed if it has records)")
    g = ap.add_mutually_exclusive_group()
    g.add_argument("--scheduler", help="address of a running Dask scheduler (tcp://host:8786)")
    g.add_argument("--workers", type=int, help="start a LocalCluster of N single-threaded workers")
    ap.add_argument("--ship", action="store_true", help="send the harness and the files to the workers")
    ap.add_argument("--harness", help="the harness binary (default: $HARNESS or target/release/harness)")
    ap.add_argument("--chunk", type=int, help="points per task (default: about 4 tasks per worker, at most 16)")
    ap.add_argument("--quiet", "-q", action="store_true")
    a = ap.parse_args(argv)

    harness = find_harness(a.harness)
    sweep_file = a.file.resolve()
    p = subprocess.run([str(harness), "sweep", str(sweep_file), "--plan"], capture_output=True, text=True)
    if p.returncode != 0:
        sys.stderr.write(p.stderr)
        return p.returncode
    plan = json.loads(p.stdout)
    points_dir = a.out / "points"
    try:
        points_dir.mkdir(parents=True, exist_ok=True)
        probe = points_dir / f".probe-{os.getpid()}"
        probe.write_text("probe")
        probe.unlink()
    except OSError as e:
        print(f"sweep_dask: error: --out: \"{a.out}\" is not writable: {e}", file=sys.stderr)
        return 2
    done = set()
    for f in points_dir.glob("[0-9]*.json"):
        try:
            rec = json.loads(f.read_text())
        except ValueError:
            continue
        if rec.get("fingerprint") == plan["fingerprint"]:
            done.add(rec["index"])
    todo = [i for i in range(plan["count"]) if i not in done]

    from dask.distributed import Client, LocalCluster, as_completed

    cluster = None
    if a.scheduler:
        client = Client(a.scheduler)
    else:
        cluster = LocalCluster(n_workers=a.workers or 1, threads_per_worker=1, processes=True,
                               dashboard_address=None)
        client = Client(cluster)
    try:
        extra = {}
        if a.ship:
            bundle = make_bundle(harness, plan["files"])
            root = Path(os.path.commonpath([str(Path(f).parent) for f in plan["files"]]))
            extra = {"bundle": client.scatter(bundle, broadcast=True),
                     "sweep_rel": str(sweep_file.relative_to(root))}
        workers = sum(client.nthreads().values())
        futures = [client.submit(run_points, c, str(harness), str(sweep_file), pure=False, **extra)
                   for c in chunks(todo, workers, a.chunk)]
        errors = []
        n = 0
        for fut in as_completed(futures):
            try:
                texts, why = fut.result()
            except Exception as e:  # a worker lost: report, go on
                errors.append(str(e))
                continue
            if why is not None:
                errors.append(why)
            for text in texts:
                rec = json.loads(text)
                write_atomic(points_dir / f"{rec['index']}.json", text)
            n += len(texts)
            if not a.quiet and sys.stderr.isatty():
                print(f"\rsweep_dask: {n}/{len(todo)} points", end="", file=sys.stderr)
        if not a.quiet and sys.stderr.isatty():
            print(file=sys.stderr)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    if errors:
        for e in errors[:10]:
            print(f"sweep_dask: error: {e}", file=sys.stderr)
        print(f"sweep_dask: {len(errors)} tasks left points without a record; run again to resume",
              file=sys.stderr)
        return 1
    p = subprocess.run([str(harness), "sweep", str(sweep_file), "--out", str(a.out), "--assemble", "--quiet"],
                       capture_output=True, text=True)
    sys.stderr.write(p.stderr)
    if not a.quiet and p.returncode in (0, 3):
        print(f"sweep_dask: {plan['count']} points ({len(done)} resumed, {len(todo)} run); "
              f"results in {a.out / 'results.csv'}", file=sys.stderr)
    return p.returncode


if __name__ == "__main__":
    sys.exit(main())
