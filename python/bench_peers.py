"""Peers of `harness bench`: the oscillator chain stepped by other masters.

The chain is the one `harness bench` steps with our master: `n` copies of
`oscillator.fmu`, Gauss-Seidel, `m{i-1}.x -> m{i}.F`, `m0.F = 0`, `steps` steps of `h`.
Peers: `fmpy` (a hand loop over `FMU2Slave`: setReal, doStep, getReal per FMU and step,
the calls our master makes) and `ecos` (ecospy). Initialization is not timed; each timing
is the best of `repeat`. A peer whose package is not importable is reported as
`{"status": "not installed"}`; one that fails as `{"status": "failed", "error": ...}`.

    python bench_peers.py FMU [--chain 10] [--steps 20000] [--repeat 3] [--peers fmpy,ecos]

prints one JSON object on stdout (see `main`).
"""

import argparse
import importlib
import json
import sys
import time

PEERS = ("fmpy", "ecos")
MODULES = {"fmpy": "fmpy", "ecos": "ecospy"}


def time_fmpy(fmu, n, steps, h):
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(fmu)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    vr_f, vr_x = [vr["F"]], [vr["x"]]
    unzip = extract(fmu)
    slaves = []
    try:
        for i in range(n):
            s = FMU2Slave(
                guid=md.guid,
                unzipDirectory=unzip,
                modelIdentifier=md.coSimulation.modelIdentifier,
                instanceName=f"m{i}",
            )
            s.instantiate()
            s.setupExperiment(startTime=0.0, stopTime=steps * h)
            s.enterInitializationMode()
            s.exitInitializationMode()
            slaves.append(s)
        t0 = time.perf_counter()
        for k in range(steps):
            t = k * h
            f = 0.0
            for s in slaves:
                s.setReal(vr_f, [f])
                s.doStep(t, h)
                f = s.getReal(vr_x)[0]
        return time.perf_counter() - t0
    finally:
        for s in slaves:
            s.terminate()
            s.freeInstance()


def time_ecos(fmu, n, steps, h):
    from ecospy import EcosSimulation, EcosSimulationStructure

    ss = EcosSimulationStructure()
    for i in range(n):
        ss.add_model(f"m{i}", str(fmu))
    for i in range(1, n):
        ss.make_real_connection(f"m{i - 1}::x", f"m{i}::F")
    with EcosSimulation(structure=ss, step_size=h) as sim:
        sim.init()
        sim.set_real("m0::F", 0.0)
        t0 = time.perf_counter()
        sim.step(steps)
        dt = time.perf_counter() - t0
        if abs(sim.get_time() - steps * h) > 0.5 * h:
            raise RuntimeError(f"ecos stopped at t = {sim.get_time()}, not {steps * h}")
        # ecos accepts a connection to a name it lacks silently: check the chain is live.
        if n > 1 and sim.get_real(f"m{n - 1}::F") != sim.get_real(f"m{n - 2}::x"):
            raise RuntimeError("ecos: the chain's last connection carries no value")
        sim.terminate()
    ss.free()
    return dt


TIMERS = {"fmpy": time_fmpy, "ecos": time_ecos}


def measure(peer, fmu, n, steps, h, repeat):
    try:
        mod = importlib.import_module(MODULES[peer])
    except ImportError:
        return {"status": "not installed"}
    version = getattr(mod, "__version__", None)
    if version is None:
        try:
            from importlib.metadata import version as dist_version

            version = dist_version(MODULES[peer])
        except Exception:
            version = "unknown"
    try:
        best = min(TIMERS[peer](fmu, n, steps, h) for _ in range(max(1, repeat)))
    except Exception as e:  # a peer's failure is a figure we report, not our crash
        return {"status": "failed", "version": version, "error": f"{type(e).__name__}: {e}"}
    return {
        "status": "ok",
        "version": version,
        "seconds": best,
        "ns_per_fmu_step": best / (n * steps) * 1e9,
    }


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("fmu", help="oscillator.fmu")
    ap.add_argument("--chain", type=int, default=10)
    ap.add_argument("--steps", type=int, default=20000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--step-size", type=float, default=0.001)
    ap.add_argument("--peers", default=",".join(PEERS))
    a = ap.parse_args(argv)
    peers = [p for p in a.peers.split(",") if p]
    unknown = [p for p in peers if p not in PEERS]
    if unknown:
        ap.error(f"--peers: unknown peer {unknown[0]!r} (known: {', '.join(PEERS)})")
    if a.chain < 1 or a.steps < 1:
        ap.error(f"--chain and --steps must be >= 1 (got {a.chain}, {a.steps})")
    out = {
        "chain": a.chain,
        "steps": a.steps,
        "step_size": a.step_size,
        "repeat": a.repeat,
        "peers": {p: measure(p, a.fmu, a.chain, a.steps, a.step_size, a.repeat) for p in peers},
    }
    json.dump(out, sys.stdout)
    sys.stdout.write("\n")


if __name__ == "__main__":
    main()
