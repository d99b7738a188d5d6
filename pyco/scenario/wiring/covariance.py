"""``[covariance]``: the covariance monitor of the loop named by ``axis``."""
from __future__ import annotations

from ...components.covariance import CovarianceMonitor
from .board import Board


def wire(b: Board) -> None:
    cv = b.scn.covariance
    T = b.period
    b.add(CovarianceMonitor("cov", T, window=cv.window, method=cv.method, lag=cv.lag,
                            pairing_offset=cv.pairing_offset))
    b.connect("cov.theta", b.loop_measurement, b.delay)
    if cv.method != "theta_past":
        # past thrusts only (one period late): breaks thrust -> cov -> gain -> thrust
        b.connect("cov.thrust", f"{b.loop}.thrust", T)
        b.connect("cov.thrust_stamp", f"{b.loop}.stamp", T)
    if cv.method == "aligned":
        b.connect("cov.theta_stamp", b.stamp, b.delay)
    b.main["cov"] = "cov.cov"
    b.settings.update({"window": cv.window, "cov_method": cv.method})
