# Controller FMU alone under fmpy with logging on: inputs held at the static balance of
# 400 kg (x1 = x2 = 0, a_s = 0); does it log one warning naming the bound?
import sys, numpy as np
from fmpy import simulate_fmu
fmu = sys.argv[1]
x3 = 1.0133 + 400 * 9.807 / (0.0072 * 1e5)
msgs = []
def logger(comp, name, status, category, message):
    msgs.append((status, category.decode(), message.decode()))
for pe, sb in [(0.0, True), (20.0, True), (20.0, False)]:
    msgs.clear()
    simulate_fmu(fmu, stop_time=4.0, output_interval=1e-3, step_size=1e-3,
                 start_values={"x3": x3, "pe_rate": pe, "network_enabled": False, "static_balance_start": sb},
                 debug_logging=True, logger=logger, fmi_call_logger=None)
    w = [m for m in msgs if m[0] == 1]  # fmi2Warning
    print(f"pe_rate {pe} static_balance_start {sb}: {len(w)} warning(s)")
    for m in w:
        print("   ", m[2][:220])
