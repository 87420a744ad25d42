#!/usr/bin/env python3
"""Writes the scenario files of scenarios.md section 2 into this directory.

Run from anywhere: python3 scenarios/generate.py. The files are checked in; this script
only keeps them consistent (one place for the mass stages, setpoints, windows).
"""
import json
import os

HERE = os.path.dirname(os.path.abspath(__file__))
PLANT = "../target/fmu/mrd_aas_plant.fmu"
CONTROLLER = "../target/fmu/mrd_aas_controller.fmu"
ROAD_SEED = 1

# Mass stages (scenarios.md section 2): 300 kg until t1, 330, 360, 330, 300 after t4;
# t1..t4 = 4, 8, 12, 16 s, each change a 0.5 s ramp starting at the stage time.
MASS_STAGES = [[0, 300], [4, 300], [4.5, 330], [8, 330], [8.5, 360], [12, 360],
               [12.5, 330], [16, 330], [16.5, 300]]
TAU_K = {"tau1": 0.010, "tau2": 0.020, "tau3": 0.030}
DISTURBANCE = "0.018*math::cos(0.01*t)"

CONNECTIONS = {
    # The ride-height sensor measures the deflection (body to axle).
    "ride_height": [("plant.delta", "controller.x1"), ("plant.delta_dot", "controller.x2"),
                    ("plant.p", "controller.x3")],
    # The paper writes x1 = z_s, the body's absolute displacement.
    "literal": [("plant.z_s", "controller.x1"), ("plant.v_s", "controller.x2"),
                ("plant.p", "controller.x3")],
}
# A body accelerometer (issue 13): read only by the prediction-error term of the mass
# estimator (pe_rate > 0, pe_accel = a_s_input); the paper's law ignores it.
ACCELEROMETER = ("plant.a_s", "controller.a_s")
ACTUATION = ["duty_inflate", "duty_deflate", "damper_current"]


def tracking(connection):
    delta = {"name": "delta", "height": "plant.delta", "reference": "controller.x_d"}
    z_s = {"name": "z_s", "height": "plant.z_s", "reference": "controller.x_d"}
    # The controlled height first; the other view second.
    return [delta, z_s] if connection == "ride_height" else [z_s, delta]


def scenario(description, *, law, tau, speed, road, connection, mass, setpoint,
             windows, events, stage_ends, stop_time=20.0, gains="paper"):
    conns = [{"from": a, "to": b} for a, b in CONNECTIONS[connection] + [ACCELEROMETER]]
    for name in ACTUATION:
        c = {"from": f"controller.{name}", "to": f"plant.{name}"}
        if tau:
            c["delay"] = tau
        conns.append(c)
    return {
        "description": description,
        "fmus": [
            {"name": "plant", "path": PLANT,
             "parameters": {"road_class": road or "flat", "road_seed": ROAD_SEED,
                            "v": speed, "init_mode": "static_equilibrium"}},
            {"name": "controller", "path": CONTROLLER,
             "parameters": {"law": law, "tau_k": TAU_K[tau] if tau else 0.0,
                            **({"gains": gains} if gains else {})}},
        ],
        "start_time": 0.0,
        "stop_time": stop_time,
        "step": 0.001,
        "coupling": {"scheme": "gauss-seidel", "order": ["controller", "plant"]},
        "connections": conns,
        "signals": [
            {"to": "plant.m_s", **mass},
            {"to": "controller.height_setpoint", **setpoint},
            {"to": "plant.d_n", "expr": DISTURBANCE},
        ],
        "metrics": {
            "tracking": tracking(connection),
            "settle_band": 0.001,
            "windows": windows,
            "events": events,
            "mass": {"actual": "plant.m_s", "estimate": "controller.m_s_hat",
                     "stage_ends": stage_ends, "bound_after": 2.0,
                     "bounds": ["controller.m_min", "controller.m_max"]},
            "body_acceleration": "plant.a_s",
            "air_in": "plant.mdot_in",
            "air_out": "plant.mdot_out",
            "lowpass_hz": 0.5,
        },
    }


def variants():
    for conn in ["ride_height", "literal"]:
        for road in ["B", None]:
            suffix = ("_literal" if conn == "literal" else "") + ("" if road else "_flat")
            conn_text = ("ride-height connection (delta -> x1, delta_dot -> x2, p -> x3)"
                         if conn == "ride_height" else
                         "paper-literal connection (z_s -> x1, v_s -> x2, p -> x3)")
            yield conn, road, suffix, conn_text


def dumps(x, indent=0):
    """JSON with short arrays of numbers/strings on one line (tables stay readable)."""
    pad = "  " * indent
    if isinstance(x, dict):
        items = [f'{pad}  {json.dumps(k)}: {dumps(v, indent + 1)}' for k, v in x.items()]
        return "{\n" + ",\n".join(items) + f"\n{pad}}}" if items else "{}"
    if isinstance(x, list):
        flat = all(not isinstance(v, (dict, list)) for v in x)
        pairs = all(isinstance(v, list) and all(not isinstance(w, (dict, list)) for w in v) for v in x)
        if flat:
            return "[" + ", ".join(json.dumps(v) for v in x) + "]"
        if pairs:
            return "[" + ", ".join(dumps(v) for v in x) + "]"
        items = [f"{pad}  {dumps(v, indent + 1)}" for v in x]
        return "[\n" + ",\n".join(items) + f"\n{pad}]"
    return json.dumps(x)


def main():
    files = {}
    stage_windows = [[0, 4], [4, 8], [8, 12], [12, 16], [16, 20]]
    for fig, speed in [("fig6a", 40.0), ("fig6b", 100.0)]:
        for tau in ["tau1", "tau2", "tau3"]:
            for conn, road, suffix, conn_text in variants():
                road_text = f"road class B at {speed:g} km/h" if road else f"flat road ({speed:g} km/h)"
                files[f"{fig}_{tau}{suffix}.json"] = scenario(
                    f"{fig}: height tracking +50 mm from t = 0, mass stages 300/330/360/330/300 kg "
                    f"(changes at 4, 8, 12, 16 s, 0.5 s ramps), delay {tau} on the controller-to-plant "
                    f"connections (controller tau_k = {TAU_K[tau]} s), adaptive law, {road_text}, "
                    f"{conn_text}. Also the data of fig7 (mass estimate) and, for tau3, fig8 (damper force).",
                    law="adaptive", tau=tau, speed=speed, road=road, connection=conn,
                    mass={"table": MASS_STAGES},
                    setpoint={"value": 0.05},
                    windows=stage_windows, events=[0, 4, 8, 12, 16],
                    stage_ends=[4, 8, 12, 16, 20])
    for law in ["adaptive", "hmpc", "pi"]:
        for conn, road, suffix, conn_text in variants():
            road_text = "road class B at 40 km/h" if road else "flat road (40 km/h)"
            files[f"table3_{law}{suffix}.json"] = scenario(
                f"table3: law {law}, 300 kg, no delay, setpoint 0 until 5 s, +50 mm at 5 s, 0 at 13 s, "
                f"{road_text}, {conn_text}. Windows 0-5, 5-10, 10-13, 13-15, 15-20 s.",
                law=law, tau=None, speed=40.0, road=road, connection=conn,
                mass={"value": 300.0},
                setpoint={"table": [[0, 0.0], [5, 0.05], [13, 0.0]], "interpolation": "step"},
                windows=[[0, 5], [5, 10], [10, 13], [13, 15], [15, 20]], events=[0, 5, 13],
                stage_ends=[20])
    # The files above pin the paper's gains (`gains = "paper"`: their numbers are the
    # paper's law whatever the FMU's default preset, which is `tuned`). Issue 13's added
    # cases (ride-height connection, tau3, adaptive law; also pinned to the paper preset, so
    # a file means the same law whatever the default; the tuned preset runs them with
    # `controller.gains = "tuned"`, studies/held_out.py): estimator drift at constant mass
    # over 200 s on road B, road class C at 100 km/h, and a true mass above m_max.
    files["drift200_tau3.json"] = scenario(
        "drift200: m_s_hat drift at constant mass: 300 kg, height +50 mm from t = 0 for 200 s, "
        "delay tau3 (controller tau_k = 0.03 s), adaptive law, road class B at 40 km/h, "
        "ride-height connection. Windows of 50 s.",
        law="adaptive", tau="tau3", speed=40.0, road="B", connection="ride_height",
        mass={"value": 300.0}, setpoint={"value": 0.05},
        windows=[[0, 50], [50, 100], [100, 150], [150, 200]], events=[0],
        stage_ends=[200], stop_time=200.0, gains="paper")
    files["fig6b_tau3_roadC.json"] = scenario(
        "fig6b on road class C: height tracking +50 mm from t = 0, mass stages "
        "300/330/360/330/300 kg (changes at 4, 8, 12, 16 s, 0.5 s ramps), delay tau3 "
        "(controller tau_k = 0.03 s), adaptive law, road class C at 100 km/h, ride-height "
        "connection.",
        law="adaptive", tau="tau3", speed=100.0, road="C", connection="ride_height",
        mass={"table": MASS_STAGES}, setpoint={"value": 0.05},
        windows=stage_windows, events=[0, 4, 8, 12, 16], stage_ends=[4, 8, 12, 16, 20],
        gains="paper")
    files["mass400_tau3_flat.json"] = scenario(
        "mass400: a true sprung mass of 400 kg, above the estimator's m_max = 380 kg: height "
        "+50 mm from t = 0, delay tau3 (controller tau_k = 0.03 s), adaptive law, flat road "
        "(40 km/h), ride-height connection. The controller warns once naming the bound.",
        law="adaptive", tau="tau3", speed=40.0, road=None, connection="ride_height",
        mass={"value": 400.0}, setpoint={"value": 0.05},
        windows=[[0, 5], [5, 10], [10, 20]], events=[0], stage_ends=[20], gains="paper")
    for name, s in sorted(files.items()):
        with open(os.path.join(HERE, name), "w") as f:
            f.write(dumps(s) + "\n")
    print(f"wrote {len(files)} scenario files to {HERE}")


if __name__ == "__main__":
    main()
