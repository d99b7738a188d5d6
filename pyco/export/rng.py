"""The observer's noise in C: numpy's ``default_rng(seed).standard_normal`` reproduced exactly.

The ideal observer (:mod:`pyco.components.observer`) draws its noise from
``numpy.random.default_rng(seed)``: a PCG64 generator (128-bit LCG, XSL-RR
output) seeded through ``SeedSequence``, and numpy's 256-strip ziggurat for
the standard normal.  Its C twin (``pyco/export/c/part/rng.h``) implements the
same three steps in portable C99 (128-bit arithmetic on two 64-bit words), so
the observer FMU and the Python observer give the same numbers bit for bit
and no scenario's numbers change.

The ziggurat needs numpy's tables.  ``ki`` (acceptance thresholds) and ``fi``
(the density at the strip edges) are computed here from the strip edges with
the construction of Marsaglia and Tsang (r = 3.6541528853610088, strip area
v = 0.0049286732339746519); ``wi`` (strip width / 2^52) enters every returned
value, and the doubles computed on this machine differ from numpy's in the
last digits (the recursion amplifies libm's rounding), so they are recovered
from numpy itself: for every strip the one double ``w`` with
``rabs * w == |x|`` for the returned values ``x`` of that strip (``rabs``
from the same generator's raw 64-bit draws).  ``python -m pyco.export.rng``
rewrites the header; ``tests/test_part_fmus.py`` checks the C generator
against numpy over a long run of draws.  ``ki`` and ``fi`` only decide
between the fast and the slow path of a draw: a difference in their last
bits changes a draw only if a raw value falls within that difference of a
threshold (a probability of order 1e-14 per draw).
"""

from __future__ import annotations

import math
from pathlib import Path

__all__ = ["ziggurat_tables", "ziggurat_header", "HEADER"]

#: the generated C header of the tables
HEADER = Path(__file__).resolve().parent / "c" / "part" / "ziggurat.h"

_R = 3.6541528853610087963519472518
_V = 0.0049286732339746519
_N = 256
_MASK52 = (1 << 52) - 1


def _edges():
    import numpy as np

    def pdf(x):
        return np.exp(-0.5 * x * x)

    x = np.zeros(_N)
    x[0] = _R
    for i in range(1, _N - 1):
        x[i] = np.sqrt(-2.0 * np.log(pdf(x[i - 1]) + _V / x[i - 1]))
    return x[::-1], pdf


def _walk(raw, ki, wi, fi, n):
    """The strip and ``rabs`` of each of ``n`` draws from numpy's raw 64-bit stream ``raw``
    (None for a draw from the tail), following numpy's fast and slow paths."""
    pos = 0

    def nxt():
        nonlocal pos
        pos += 1
        return int(raw[pos - 1])

    def uniform():
        return (nxt() >> 11) * (1.0 / 9007199254740992.0)

    out: list[tuple[int, int] | None] = []
    while len(out) < n:
        r = nxt()
        idx = r & 0xFF
        r >>= 8
        rabs = (r >> 1) & _MASK52
        x = rabs * wi[idx]
        if rabs < ki[idx]:
            out.append((idx, rabs))
        elif idx == 0:
            while True:
                xx = -0.27366123732975828 * math.log1p(-uniform())
                yy = -math.log1p(-uniform())
                if yy + yy > xx * xx:
                    out.append(None)
                    break
        elif (fi[idx - 1] - fi[idx]) * uniform() + fi[idx] < math.exp(-0.5 * x * x):
            out.append((idx, rabs))
    return out


def _recover_wi(ki, wi, fi, seed=7, draws=400_000):
    """numpy's strip widths: for each strip the double that reproduces its returned values."""
    import numpy as np

    values = np.random.default_rng(seed).standard_normal(draws)
    raw = np.random.default_rng(seed).bit_generator.random_raw(draws * 3)
    samples: dict[int, list] = {}
    for info, x in zip(_walk(raw, ki, wi, fi, draws), values, strict=True):
        if info is not None and len(samples.setdefault(info[0], [])) < 40:
            samples[info[0]].append((info[1], abs(float(x))))
    result = list(wi)
    for idx in range(_N):
        pairs = samples.get(idx)
        if not pairs:
            raise RuntimeError(f"strip {idx} was never sampled")
        up = dn = result[idx]
        candidates = [up]
        for _ in range(4000):
            up, dn = math.nextafter(up, math.inf), math.nextafter(dn, -math.inf)
            candidates += [up, dn]
        found = [c for c in candidates if all(rabs * c == v for rabs, v in pairs)]
        if len(found) != 1:
            raise RuntimeError(f"strip {idx}: {len(found)} widths reproduce numpy's values")
        result[idx] = found[0]
    return result


def ziggurat_tables():
    """``(ki, wi, fi)`` of numpy's standard normal ziggurat (see the module docstring)."""
    import numpy as np

    x, pdf = _edges()
    ki = [0] * _N
    ratio = np.round(x[:-1] / x[1:] * 2.0**52).astype(np.uint64)
    for i in range(1, _N):
        ki[i] = int(ratio[i - 1])
    ki[0] = int(np.round(x.max() * pdf(x.max()) / _V * 2.0**52))
    wi = [float(v) for v in x / 2.0**52]
    wi[0] = float(_V / pdf(x.max()) / 2.0**52)
    fi = [float(v) for v in pdf(x)]
    wi = _recover_wi(ki, wi, fi)
    return ki, wi, fi


def ziggurat_header() -> str:
    ki, wi, fi = ziggurat_tables()

    def rows(values, fmt):
        return ",\n".join("    " + ", ".join(fmt(v) for v in values[k : k + 3]) for k in range(0, len(values), 3))

    return (
        "/* numpy's standard normal ziggurat tables: generated by `python -m pyco.export.rng`\n"
        " * (see pyco/export/rng.py for how each table is obtained); do not edit. */\n"
        "#ifndef PYCO_ZIGGURAT_H\n#define PYCO_ZIGGURAT_H\n\n"
        f"static const uint64_t zig_ki[{_N}] = {{\n" + rows(ki, lambda v: f"UINT64_C({v})") + "\n};\n\n"
        f"static const double zig_wi[{_N}] = {{\n" + rows(wi, float.hex) + "\n};\n\n"
        f"static const double zig_fi[{_N}] = {{\n" + rows(fi, float.hex) + "\n};\n\n"
        "#endif\n"
    )


if __name__ == "__main__":  # pragma: no cover
    HEADER.write_text(ziggurat_header())
    print(f"wrote {HEADER}")
