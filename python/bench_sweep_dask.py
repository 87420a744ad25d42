#!/usr/bin/env python3
"""Dask speed figures of issue 12: a LocalCluster of 2 workers vs 1 on the same points
(default studies/bench.json: 64 points of a 5 s scenario). Times the tasks only (submit
to the last result), not the cluster's start; prints the load average beside them
(the machine may be shared). Target: speed-up >= 1.6.

    .venv/bin/python python/bench_sweep_dask.py [SWEEP_FILE] [--workers 1,2]
"""

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import harness_path  # noqa: E402
import sweep_dask  # noqa: E402


def load() -> str:
    return " ".join(Path("/proc/loadavg").read_text().split()[:3])


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("file", nargs="?", default=str(harness_path.REPO / "studies" / "bench.json"))
    ap.add_argument("--workers", default="1,2")
    ap.add_argument("--harness")
    ap.add_argument("--chunk", type=int, help="points per task (default: as sweep_dask.py)")
    a = ap.parse_args()
    harness = sweep_dask.find_harness(a.harness)
    sweep_file = str(Path(a.file).resolve())
    plan = json.loads(subprocess.run([str(harness), "sweep", sweep_file, "--plan"],
                                     capture_output=True, text=True, check=True).stdout)
    n = plan["count"]
    from dask.distributed import Client, LocalCluster, wait

    print(f"bench_sweep_dask: {a.file} ({n} points), {os.cpu_count()} CPUs")
    ref = None
    for w in [int(x) for x in a.workers.split(",")]:
        with LocalCluster(n_workers=w, threads_per_worker=1, processes=True, dashboard_address=None) as cl, \
                Client(cl) as client:
            before = load()
            t = time.perf_counter()
            futs = [client.submit(sweep_dask.run_points, c, str(harness), sweep_file, pure=False)
                    for c in sweep_dask.chunks(list(range(n)), w, a.chunk)]
            wait(futs)
            records = [json.loads(t) for f in futs for t in f.result()[0]]
            wall = time.perf_counter() - t
        inside = sum(r["seconds"] for r in records)
        line = (f"workers {w}: {wall:.2f} s wall, {wall / n * 1e3:.1f} ms per point "
                f"({inside / n * 1e3:.1f} ms of it the harness's own evaluation)")
        if ref is None:
            ref = wall
        else:
            line += f", speed-up {ref / wall:.2f}"
        failed = sum(1 for r in records if not r["ok"]) + n - len(records)
        print(f"{line}; {failed} failed; load average {before} -> {load()}")
    print("target (issue 12): speed-up >= 1.6 with 2 workers. Figures under load are not the machine's best.")
    return 0


if __name__ == "__main__":
    sys.exit(main())
