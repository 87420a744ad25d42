#!/usr/bin/env python3
"""Run a scenario of `harness run` (scenarios/*.json) with fmpy alone.

    .venv/bin/python python/run_scenario.py scenarios/fig6a_tau3.json --out out/py
    .venv/bin/python python/run_scenario.py scenarios/table3_adaptive.json --stop-time 2

Writes OUT/<fmu>.csv in the layout of `harness run` (same algorithm: the values agree
with the harness to round-off) and OUT/summary.json (status, coupling, connections; the
metrics are the harness's job). Exit codes as `harness run`: 0 complete, 1 the results
could not be written, 2 bad input, 3 the simulation failed (rows so far written), 4
complete under --strict but an FMU returned fmi2Warning or logged a warning. `--fmu-log`
and `--strict` as in `harness run`.
"""

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from cosim.master import EXIT_INPUT, EXIT_OUTPUT, LOG_LEVELS, ScenarioError, run  # noqa: E402
from cosim.outdir import OutDirError  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("scenario", type=Path, help="the scenario JSON file")
    ap.add_argument("--out", type=Path, help="output directory [default: out/py/<scenario file stem>]")
    ap.add_argument("--stop-time", type=float, help="stop at this time instead of the scenario's stop_time (s)")
    ap.add_argument("-q", "--quiet", action="store_true", help="no FMU log echo, no closing line")
    ap.add_argument("--fmu-log", choices=LOG_LEVELS, default="warning", metavar="LEVEL",
                    help="what the FMUs log (the categories enabled with fmi2SetDebugLogging) and what "
                         "is echoed on stderr (the first 5 messages per FMU, then a count): "
                         + ", ".join(LOG_LEVELS) + " [default: warning]")
    ap.add_argument("--strict", action="store_true",
                    help="fail the run with exit code 4 if any FMU returns fmi2Warning or logs a warning "
                         "(the results are still written)")
    try:
        a = ap.parse_args(argv)
    except SystemExit as e:
        # argparse's usage error is bad input (2), as the harness's.
        return int(e.code or 0)
    out = a.out or Path("out") / "py" / a.scenario.stem
    try:
        o = run(a.scenario, out, stop_time=a.stop_time, quiet=a.quiet, fmu_log=a.fmu_log, strict=a.strict)
    except (ScenarioError, OutDirError) as e:
        print(f"run_scenario: error: {e}", file=sys.stderr)
        return EXIT_INPUT
    except OSError as e:
        print(f"run_scenario: error: cannot write the results: {e}", file=sys.stderr)
        return EXIT_OUTPUT
    if not o.complete and o.last_time is None:
        print(f"run_scenario: FAILED before the first row: {o.error}. Nothing written; {out} left as it was.",
              file=sys.stderr)
    elif not o.complete:
        print(f"run_scenario: INCOMPLETE: {o.error}. Results up to t = {o.last_time} s written to {out} "
              "(marked incomplete in summary.json).", file=sys.stderr)
    elif not a.quiet:
        print(f"run_scenario: {a.scenario}: {o.n_steps} steps in {o.wall_seconds:.2f} s "
              f"({o.wall_seconds / max(o.n_steps, 1) * 1e6:.0f} us per step, initialization "
              f"{o.init_seconds:.2f} s more); results in {out}", file=sys.stderr)
    if o.warnings > 0 and (not a.quiet or a.strict):
        per = [f"'{n}' {w} fmi2Warning returns, {lw} warning messages" for n, w, lw in o.per_fmu if w + lw > 0]
        print(f"run_scenario: {'--strict: ' if a.strict else ''}FMU warnings: {', '.join(per)} "
              "(per FMU in summary.json)", file=sys.stderr)
    return o.exit_code


if __name__ == "__main__":
    sys.exit(main())
