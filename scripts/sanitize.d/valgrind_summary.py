"""Sorts a valgrind memcheck log into reports that pass through an FMU library and the
interpreter's own (CPython, numpy, ld.so), and counts bytes definitely lost in each.

Usage: valgrind_summary.py LOG FMU_ID...   Exit 1 if any report touches an FMU library.
"""
import re
import sys

log, fmu_ids = sys.argv[1], sys.argv[2:]
records, cur = [], []
for line in open(log, errors="replace"):
    body = re.sub(r"^==\d+== ?", "", line.rstrip("\n"))
    if body == "":
        if cur:
            records.append(cur)
        cur = []
    else:
        cur.append(body)
if cur:
    records.append(cur)

def touches_fmu(rec):
    return any(fid in l or "fmi2" in l for l in rec[1:] for fid in fmu_ids)

counts = {"fmu": [0, 0], "interpreter": [0, 0]}  # errors, bytes definitely lost
shown = 0
for rec in records:
    head = rec[0]
    leak = re.match(r"([\d,]+) (?:\([\d,]+ direct, [\d,]+ indirect\) )?bytes in [\d,]+ blocks are definitely lost", head)
    error = re.match(r"(Invalid|Conditional jump|Use of uninitialised|Syscall param|Mismatched|Source and destination|Argument)", head)
    if not (leak or error):
        continue
    who = "fmu" if touches_fmu(rec) else "interpreter"
    if leak:
        counts[who][1] += int(leak.group(1).replace(",", ""))
    else:
        counts[who][0] += 1
    if who == "fmu" and shown < 5:
        print("\n".join(rec[:14]) + "\n")
        shown += 1
print(f"valgrind: FMU libraries: {counts['fmu'][0]} errors, {counts['fmu'][1]} bytes definitely lost; "
      f"interpreter's own: {counts['interpreter'][0]} errors, {counts['interpreter'][1]} bytes definitely lost")
sys.exit(1 if counts["fmu"] != [0, 0] else 0)
