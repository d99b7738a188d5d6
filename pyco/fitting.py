"""The least-squares line ``y = a x + b`` that sweeps, calibrations and the reproduction fit."""

from __future__ import annotations

import numpy as np

#: a fit of fewer points than this has no error estimate (a line through 2 points fits them exactly)
MIN_FIT_POINTS = 3


def linear_fit(x, y) -> dict:
    """Least-squares ``y = a x + b`` with the mean and median absolute errors.

    Points with a non-finite x or y are left out.  With fewer than 2 usable points (or one x
    for all) there is no line: ``a`` and ``b`` are None; with fewer than
    :data:`MIN_FIT_POINTS` the line passes through every point and its errors are None.
    ``note`` says why, whenever the fit is absent or weak (else it is None).
    """
    x, y = np.asarray(x, float), np.asarray(y, float)
    ok = np.isfinite(x) & np.isfinite(y)
    left_out = int((~ok).sum())
    x, y = x[ok], y[ok]
    n = int(len(x))
    usable = f"{n} usable point{'s' if n != 1 else ''}" + (f" ({left_out} without both values)" if left_out else "")
    empty = {"a": None, "b": None, "mae": None, "median_ae": None, "n": n}
    if n < 2:
        return {**empty, "note": f"no fit: {usable}, a line needs at least 2 and an error estimate {MIN_FIT_POINTS}"}
    if np.ptp(x) == 0:
        return {**empty, "note": f"no fit: the {usable} share one x = {x[0]:g}"}
    a, b = np.polyfit(x, y, 1)
    res = np.abs(y - (a * x + b))
    weak = n < MIN_FIT_POINTS
    return {
        "a": float(a),
        "b": float(b),
        "mae": None if weak else float(res.mean()),
        "median_ae": None if weak else float(np.median(res)),
        "n": n,
        "note": f"weak fit: {usable}, the line passes through them (no error estimate below {MIN_FIT_POINTS} points)"
        if weak
        else None,
    }
