"""One short fmpy-driven co-simulation of each packaged FMU, for valgrind memcheck.

Run by scripts/sanitize under `valgrind --leak-check=full`; exits 1 if a run fails.
Usage: fmpy_run.py FMU_DIR
"""
import sys
from pathlib import Path

import fmpy

fmu_dir = Path(sys.argv[1])
runs = {
    # Flat road and a short horizon keep valgrind's 20-50x slowdown bearable.
    "mrd_aas_plant": dict(start_values={"road_class": "flat"}, stop_time=0.2),
    "mrd_aas_controller": dict(start_values={}, stop_time=0.2),
    "mrd_aas_delay": dict(start_values={}, stop_time=0.2),
    "oscillator": dict(start_values={}, stop_time=0.5),
}
failed = 0
for fmu_id, args in runs.items():
    fmu = fmu_dir / f"{fmu_id}.fmu"
    try:
        result = fmpy.simulate_fmu(
            str(fmu),
            fmi_type="CoSimulation",
            output_interval=1e-3,
            **args,
        )
        print(f"fmpy_run: {fmu_id}: {len(result)} rows")
    except Exception as e:  # noqa: BLE001 - any failure is reported and counted
        print(f"fmpy_run: {fmu_id}: FAILED: {e}")
        failed += 1
sys.exit(1 if failed else 0)
