"""The envelope of an experiment: a run that leaves it stops as ``runaway``, with the state that caused it.

A run of the paper's experiments hovers near its start height or descends from it.
A run that climbs far beyond its start, or whose loop has lost its gain while the
vehicle moves, no longer measures anything: without a stop it flies on for the rest
of its end time (the adaptive hover from 45 m climbed to 1.7 km in 400 s).  This
component watches the sampled state and asks the master to stop with
``stop_reason = "runaway"`` when

``height``
    ``z > height_factor * z_start + height_margin`` (``z_start``: the height at
    the first sample); or
``gain_sign``
    (``negative_gain``, with ``watch_gain``) the gain the loop uses is negative: the
    adaptive law has driven it through zero and the loop's feedback has changed sign,
    so the controller itself pushes the vehicle away.  The stop comes at that sample,
    before the plant is stepped with the flipped command (the paper's law, whose gain
    ``K' (1 + P e)`` turns negative for ``e < -1/P``, can command a thrust of
    meganewtons for one period: a height check alone would see the vehicle only
    after it has shot up by hundreds of metres);
``gain``
    the gain the loop uses has been at or below ``gain_floor`` for at least
    ``gain_time`` seconds (without interruption) and the vehicle moves at
    ``|v_z| >= drift_speed``: the loop is open (gain 0) or its sign has flipped
    (gain < 0) while the vehicle drifts.

The stop is an event ``runaway`` whose details are the cause, the state (time,
``z``, ``v_z``, gain, the start height and the limit) and a one-line message;
:meth:`pyco.results.Result.summary` reports it as ``runaway``.  The component has
no outputs and reads only (``z, vz`` and, with ``watch_gain``, ``gain``), so a run
that stays inside its envelope is the same run with or without it.  Defaults and
bounds are those of the scenario table ``[envelope]``
(:class:`pyco.components.options.Envelope`).
"""

from __future__ import annotations

from ..events import RUNAWAY
from ..spec import check_options
from .base import Component
from .options import Envelope as _Table

# RUNAWAY (pyco.events): the stop reason of a run that left its envelope, and its event kind
__all__ = ["CAUSES", "RUNAWAY", "Envelope", "runaway_details"]

#: the causes of a runaway, in the order they are checked; an envelope FMU's output ``cause``
#: is the position in this tuple plus one (0: inside the envelope)
CAUSES = ("height", "gain_sign", "gain")


class Envelope(Component):
    """Inputs ``z, vz`` and (``watch_gain``) ``gain``; no outputs; stops a run as ``runaway``."""

    #: what each input and output means (the part FMU's model description says the same)
    docs = {
        "z": "height",
        "vz": "vertical velocity",
        "gain": "gain the loop uses (read with watch_gain)",
    }

    #: every input it can have (an instance without ``watch_gain`` has no ``gain``)
    inputs: tuple[str, ...] = ("z", "vz", "gain")
    outputs = ()
    units: dict[str, str] = {}

    def __init__(
        self,
        name,
        period,
        *,
        height_factor=_Table.default("height_factor"),
        height_margin=_Table.default("height_margin"),
        gain_floor=_Table.default("gain_floor"),
        gain_time=_Table.default("gain_time"),
        drift_speed=_Table.default("drift_speed"),
        negative_gain=_Table.default("negative_gain"),
        watch_gain=True,
        offset=0.0,
    ):
        super().__init__(name, period, offset)
        check_options(
            _Table,
            name,
            height_factor=height_factor,
            height_margin=height_margin,
            gain_floor=gain_floor,
            gain_time=gain_time,
            drift_speed=drift_speed,
            negative_gain=negative_gain,
        )
        self.negative_gain = bool(negative_gain)
        self.height_factor = float(height_factor)
        self.height_margin = float(height_margin)
        self.gain_floor = float(gain_floor)
        self.gain_time = float(gain_time)
        self.drift_speed = float(drift_speed)
        self.watch_gain = bool(watch_gain)
        self.inputs = ("z", "vz", "gain") if self.watch_gain else ("z", "vz")
        self.reset()

    def reset(self):
        super().reset()
        self._z_start: float | None = None
        self._limit = 0.0
        self._low_since: float | None = None

    def _stop(self, t, cause, z, vz, gain):
        self.events.append(
            (t, RUNAWAY, runaway_details(self, cause, t, z, vz, gain, self._z_start, self._limit, self._low_since))
        )
        self.stop_request = RUNAWAY

    def step(self, t, u):
        if self.stop_request is not None:
            return ()
        z, vz = u[0], u[1]
        gain = u[2] if self.watch_gain else None
        if self._z_start is None:
            self._z_start = z
            self._limit = self.height_factor * max(z, 0.0) + self.height_margin
        if z > self._limit:
            self._stop(t, "height", z, vz, gain)
        elif gain is not None and self.negative_gain and gain < 0.0:
            self._stop(t, "gain_sign", z, vz, gain)
        elif gain is not None:
            if gain > self.gain_floor:
                self._low_since = None
            else:
                if self._low_since is None:
                    self._low_since = t
                held = t - self._low_since
                if held >= self.gain_time - 1e-9 and abs(vz) >= self.drift_speed:
                    self._stop(t, "gain", z, vz, gain)
        return ()


def runaway_details(envelope, cause, t, z, vz, gain, z_start, limit, low_since=None) -> dict:
    """The details of the ``runaway`` event of ``cause`` (one of :data:`CAUSES`) at the sample
    ``t`` (``gain``: None without ``watch_gain``; ``low_since``: the first sample of the low
    gain, for the cause ``gain``), with its one-line message; ``envelope`` gives the limits
    (an :class:`Envelope`: the Python part or the one a user's envelope FMU replaces)."""
    e = envelope
    state = f"t = {t:.2f} s, v_z = {vz:.3g} m/s" + ("" if gain is None else f", gain {gain:.4g}")
    if cause == "height":
        message = (
            f"the height z = {z:.4g} m left its envelope {e.height_factor:g} z0 + "
            f"{e.height_margin:g} m = {limit:.4g} m (z0 = {z_start:.4g} m; {state})"
        )
    elif cause == "gain_sign":
        message = (
            f"the gain the loop uses turned negative ({gain:.4g}): the feedback changed sign (z = {z:.4g} m, {state})"
        )
    elif cause == "gain":
        held = t - low_since if low_since is not None else float("nan")
        message = (
            f"the gain has been at or below {e.gain_floor:g} for {held:.3g} s while the "
            f"vehicle drifts (|v_z| >= {e.drift_speed:g} m/s; z = {z:.4g} m, {state})"
        )
    else:  # an envelope FMU without a cause pyco knows
        message = f"the run left its envelope (cause {cause}; z = {z:.4g} m, {state})"
    details = {
        "cause": cause,
        "message": message,
        "height": z,
        "vz": vz,
        "gain": gain,
        "z_start": z_start,
        "height_limit": limit,
    }
    if cause == "gain":
        details["gain_low_since"] = low_since
    return details
