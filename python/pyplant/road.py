"""ISO 8608 road profile by harmonic superposition (plant.md section 6).

The phases come from SplitMix64 so that any implementation of plant.md reproduces the same
road bit for bit.  Evaluating 200 cosines per solver stage is slow, so the profile is
tabulated every 5 mm of travelled distance (exact z_r and dz_r/dx at the knots) and
interpolated with cubic Hermite polynomials, as the spec prescribes.
"""

import math

import numpy as np

MASK64 = (1 << 64) - 1

# ISO 8608 class roughness G_d(n0) in m^3 (geometric means of the classes).
ROAD_CLASS_GD0 = {
    "A": 16e-6,
    "B": 64e-6,
    "C": 256e-6,
    "D": 1024e-6,
    "E": 4096e-6,
    "F": 16384e-6,
    "G": 65536e-6,
    "H": 262144e-6,
}
FLAT = "flat"


class SplitMix64:
    """SplitMix64 with Python ints masked to 64 bits."""

    def __init__(self, seed: int):
        # Negative seeds (an FMI Integer is 32-bit signed) are taken modulo 2^64.
        self.state = seed & MASK64

    def next_u64(self) -> int:
        self.state = (self.state + 0x9E3779B97F4A7C15) & MASK64
        z = self.state
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & MASK64
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & MASK64
        return z ^ (z >> 31)


def road_phases(seed: int, n_road: int) -> list:
    """phi_i = 2*pi * (next_u64() >> 11) * 2^-53, drawn in order i = 1..N_road."""
    rng = SplitMix64(seed)
    # (u >> 11) < 2^53 converts to float exactly; the product by 2^-53 is exact too.
    return [2.0 * math.pi * (float(rng.next_u64() >> 11) * 2.0**-53) for _ in range(n_road)]


def normalize_road_class(value: str) -> str:
    """'flat' or one of A..H (case-insensitive); raises ValueError naming the value."""
    s = str(value).strip()
    if s.lower() == FLAT:
        return FLAT
    if s.upper() in ROAD_CLASS_GD0:
        return s.upper()
    raise ValueError(
        f"road_class = {value!r} is not a road class (expected 'flat' or one of A..H)"
    )


class RoadProfile:
    """z_r(x) = sum_i sqrt(2*G_d(n_i)*dn) * cos(2*pi*n_i*x + phi_i) - (same at x = 0)."""

    # Knots are added in chunks of at least this many, so the table grows in few steps.
    MIN_CHUNK = 8192

    def __init__(self, gd0, seed, n_road=200, n_min=0.011, n_max=2.83, n0=0.1, dx=0.005):
        if n_road < 2:
            raise ValueError(f"N_road = {n_road} must be at least 2")
        self.dx = float(dx)
        self.inv_dx = 1.0 / self.dx
        dn = (n_max - n_min) / (n_road - 1)
        n = [n_min + i * dn for i in range(n_road)]
        self.n = np.array(n)
        self.amp = np.array([math.sqrt(2.0 * (gd0 * (ni / n0) ** -2.0) * dn) for ni in n])
        self.wavenumber = 2.0 * math.pi * self.n  # rad/m
        self.phase = np.array(road_phases(seed, n_road))
        # Offset so that z_r = 0 where the run starts (the knot at x = 0).
        self.offset = 0.0
        self.offset = float(self.exact(np.array([0.0]))[0][0])
        # z: offset profile at the knots; dzdx: its slope (Python lists: fast scalar reads).
        self.z = []
        self.dzdx = []

    def exact(self, x):
        """Exact offset profile and slope at the distances x (numpy array), summed in order i."""
        z = np.zeros_like(x)
        dz = np.zeros_like(x)
        for a, w, ph in zip(self.amp, self.wavenumber, self.phase):
            arg = w * x + ph
            z += a * np.cos(arg)
            dz -= (a * w) * np.sin(arg)
        return z - self.offset, dz

    @property
    def n_knots(self) -> int:
        return len(self.z)

    def ensure(self, x_max: float):
        """Extend the knot table so that [0, x_max] is covered with a spare knot."""
        needed = int(math.floor(x_max * self.inv_dx)) + 3
        if needed <= len(self.z):
            return
        k0 = len(self.z)
        k1 = max(needed, 2 * k0, k0 + self.MIN_CHUNK)
        # Knot k sits at exactly k*dx (an integer times dx), independent of the chunking.
        chunk = 4096
        for a in range(k0, k1, chunk):
            b = min(a + chunk, k1)
            x = np.arange(a, b, dtype=np.float64) * self.dx
            z, dz = self.exact(x)
            self.z.extend(z.tolist())
            self.dzdx.extend(dz.tolist())

    def eval(self, x: float):
        """Cubic Hermite interpolation of (z_r, dz_r/dx) at distance x >= 0."""
        u = x * self.inv_dx
        k = int(u)
        if k + 1 >= len(self.z):
            self.ensure(x)
        s = u - k
        dx = self.dx
        z0 = self.z[k]
        z1 = self.z[k + 1]
        m0 = self.dzdx[k] * dx
        m1 = self.dzdx[k + 1] * dx
        s2 = s * s
        s3 = s2 * s
        zr = (2.0 * s3 - 3.0 * s2 + 1.0) * z0 + (s3 - 2.0 * s2 + s) * m0 \
            + (3.0 * s2 - 2.0 * s3) * z1 + (s3 - s2) * m1
        dzr = ((6.0 * s2 - 6.0 * s) * (z0 - z1) + (3.0 * s2 - 4.0 * s + 1.0) * m0
               + (3.0 * s2 - 2.0 * s) * m1) * self.inv_dx
        return zr, dzr
