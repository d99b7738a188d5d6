"""``[covariance]``: the covariance monitor of the loop named by ``axis``."""

from __future__ import annotations

from ..components.covariance import CovarianceMonitor
from ..components.options import Covariance
from .board import Board
from .declare import PartSpec


def wire(b: Board) -> None:
    cv = b.scn.covariance
    T = b.period
    mon = CovarianceMonitor("cov", T, window=cv.window, method=cv.method, lag=cv.lag, pairing_offset=cv.pairing_offset)
    if b.loop_command.endswith("vz_cmd") and cv.method != "theta_past":
        mon.units = {**mon.units, "cov": "m/s2"}  # cov(v_z', theta): (m/s) (1/s)
    b.add(mon)
    b.connect("cov.theta", b.loop_measurement, b.delay)
    if cv.method != "theta_past":
        # past thrusts only (one period late): breaks thrust -> cov -> gain -> thrust
        b.connect("cov.thrust", b.loop_command, T)
        b.connect("cov.thrust_stamp", f"{b.loop}.stamp", T)
    if cv.method == "aligned":
        b.connect("cov.theta_stamp", b.stamp, b.delay)
    b.main["cov"] = "cov.cov"
    b.settings.update({"window": cv.window, "cov_method": cv.method})


PART = PartSpec(name="covariance", table=Covariance, order=40, wire=wire, fmu_component="cov")
