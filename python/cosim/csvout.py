"""Result CSV in the layout `harness run` writes (cosim/src/observer/csv.rs): comma
separated, a header of quoted names exactly as in modelDescription.xml, first column
"time", one row per communication point, numbers in the shortest text that reads back to
the same bits, formatted as the Rust crate ryu does (so equal values give equal files)."""

from __future__ import annotations

import math
from pathlib import Path


def format_real(x: float) -> str:
    """ryu's `format_finite` layout of the shortest round-trip digits (which Python's
    repr also finds): `1.0`, `0.001`, `123.456`, `1e-7`, `1.5e21`, `-0.0`; `NaN`, `inf`."""
    if not math.isfinite(x):
        return "NaN" if math.isnan(x) else ("inf" if x > 0 else "-inf")
    if x == 0.0:
        return "-0.0" if math.copysign(1.0, x) < 0 else "0.0"
    r = repr(x)
    if "e" not in r:
        # Plain notation (1e-4 <= |x| < 1e16): repr and ryu write the same text.
        return r
    sign = ""
    if r[0] == "-":
        sign, r = "-", r[1:]
    mant, _, exp = r.partition("e")
    e10 = int(exp) if exp else 0
    whole, _, frac = mant.partition(".")
    digits = (whole + frac).lstrip("0")
    # value = 0.digits... scaled: position of the decimal point after the first digits
    point = len(whole) + e10 if whole != "0" else e10 - (len(frac) - len(frac.lstrip("0")))
    digits = digits.rstrip("0") or "0"
    length = len(digits)
    kk = point  # 10^(kk-1) <= |x| < 10^kk
    k = kk - length  # x = digits * 10^k
    if 0 <= k and kk <= 16:
        s = digits + "0" * (kk - length) + ".0"
    elif 0 < kk <= 16:
        s = digits[:kk] + "." + digits[kk:]
    elif -5 < kk <= 0:
        s = "0." + "0" * (-kk) + digits
    elif length == 1:
        s = digits + "e" + str(kk - 1)
    else:
        s = digits[0] + "." + digits[1:] + "e" + str(kk - 1)
    return sign + s


def quote(name: str) -> str:
    return '"' + name.replace('"', '""') + '"'


def format_cell(kind: str, v) -> str:
    if kind == "Real":
        return format_real(v)
    if kind == "Integer":
        return str(int(v))
    if kind == "Boolean":
        return "1" if v else "0"
    return quote(v)


class CsvFile:
    """`dir/<fmu>.csv` with the given columns: [(name, kind)]."""

    def __init__(self, directory: Path, fmu: str, columns: list[tuple[str, str]]):
        self.path = Path(directory) / f"{fmu}.csv"
        self.kinds = [k for _, k in columns]
        self.f = open(self.path, "w", newline="\n", encoding="utf-8")
        self.f.write(",".join([quote("time")] + [quote(n) for n, _ in columns]) + "\n")

    def write_row(self, t: float, values) -> None:
        cells = [format_real(t)]
        for kind, v in zip(self.kinds, values):
            if kind == "Real":
                r = repr(v)
                # repr is ryu's text except for exponents and non-finite values.
                cells.append(format_real(v) if ("e" in r or "n" in r) else r)
            else:
                cells.append(format_cell(kind, v))
        self.f.write(",".join(cells) + "\n")

    def close(self) -> None:
        self.f.close()
