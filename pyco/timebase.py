"""Integer-tick simulation time.

The master keeps time as an integer number of ticks of ``1/ticks_per_second``
seconds, so periods and delays never drift: the k-th sample of a component with
period P is at exactly ``k * P`` ticks, and the time handed to the FMU is the
correctly rounded ``tick / ticks_per_second``.

By default the tick is chosen automatically as the largest ``1/N`` second in
which every period, offset and delay of the system is a whole number of ticks
(so 0.03 s and 1/15 s give N = 300).  Each time value must then be a rational
number of seconds with a denominator of at most :data:`MAX_DENOMINATOR`; with an
explicit ``ticks_per_second`` every value must be a whole number of ticks.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from fractions import Fraction

from .errors import SystemBuildError

#: largest denominator accepted when a time value is read as a rational number of seconds
MAX_DENOMINATOR = 10**6
#: relative tolerance for "a whole number of ticks"
_REL_TOL = 1e-9
#: a rational reading must reproduce the float to this relative accuracy (a few ulp)
_RATIONAL_TOL = 1e-14


def as_fraction(seconds: float, what: str) -> Fraction:
    """``seconds`` as an exact rational number of seconds, or a :class:`SystemBuildError`."""
    if isinstance(seconds, Fraction):
        return seconds
    fr = Fraction(seconds).limit_denominator(MAX_DENOMINATOR)
    if abs(float(fr) - seconds) > _RATIONAL_TOL * abs(seconds):
        raise SystemBuildError(
            f"{what} = {seconds!r} s is not a rational number of seconds with a denominator "
            f"<= {MAX_DENOMINATOR}; give the system an explicit ticks_per_second"
        )
    return fr


def choose_ticks_per_second(values: Mapping[str, float]) -> int:
    """The smallest N such that every value (seconds) is a whole number of 1/N s ticks."""
    n = 1
    for what, seconds in values.items():
        n = math.lcm(n, as_fraction(seconds, what).denominator)
    return n


def to_ticks(seconds: float, ticks_per_second: int, what: str) -> int:
    """Convert ``seconds`` to a whole number of ticks, or raise naming ``what``."""
    exact = seconds * ticks_per_second
    ticks = round(exact)
    if abs(exact - ticks) > _REL_TOL * max(abs(exact), 1.0):
        raise SystemBuildError(f"{what} = {seconds!r} s is not a whole number of ticks of 1/{ticks_per_second} s")
    return int(ticks)


def check_all(values: Mapping[str, float], ticks_per_second: int) -> dict:
    """Convert every value to ticks (see :func:`to_ticks`)."""
    return {what: to_ticks(s, ticks_per_second, what) for what, s in values.items()}
