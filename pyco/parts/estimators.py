"""``[estimators]``: the thrust-based and the gain-based height estimates.

The gain-based height ``z = a K + b`` is wired only when the scenario says where
``a, b`` come from: a calibration file of ``pyco calibrate`` (``calibration``),
checked here against the scenario's own loop, or numbers typed in by hand
(``gain_a``, ``gain_b``).  What was used is recorded in the run's settings
(``calibration``, ``gain_a``, ``gain_b``); a calibration made for another loop
is a warning of the run, and the plot then leaves the estimate out.
"""

from __future__ import annotations

from ..components.estimators import GainHeightEstimator, ThrustHeightEstimator
from ..components.options import Estimators
from ..errors import ScenarioError
from .board import Board
from .declare import PartSpec


def wire(b: Board) -> None:
    es = b.scn.estimators
    T = b.period
    if es.thrust and b.command != "controller.thrust":
        raise ScenarioError(
            f"{b.where('estimators', 'thrust')}: got true, expected false: the thrust-based "
            f"estimate needs a thrust-controlled plant ({b.plant.path.name} takes vz_cmd)"
        )
    if es.thrust:
        b.add(ThrustHeightEstimator("thrust_estimator", T, mass=b.mass, g=b.g, theta_ref=b.scn.controller.theta_ref))
        b.connect("thrust_estimator.thrust", "controller.thrust")
        if b.scn.has("supervisor"):
            b.connect("thrust_estimator.theta_ref", "supervisor.theta_ref")
        b.main.update({"z_hat_thrust": "thrust_estimator.z_hat", "z_hat_thrust_valid": "thrust_estimator.valid"})
    _wire_gain(b)


def _wire_gain(b: Board) -> None:
    from ..calibration import loop_settings, read_calibration

    es = b.scn.estimators
    if es.calibration is None and es.gain_a is None:
        return
    if not b.scn.has("adaptive"):
        key = "calibration" if es.calibration is not None else "gain_a"
        raise ScenarioError(
            f"{b.where('estimators', key)}: the gain-based height reads the adaptive gain, expected an [adaptive] table"
        )
    if es.calibration is not None:
        cal = read_calibration(es.calibration)  # checked when the scenario was read
        sup = b.scn.supervisor
        landing_cov_ref = sup.landing_cov_ref if sup is not None and sup.landing else None
        settings = loop_settings(b.scn, plant=b.settings["plant"], period=b.period, mass=b.mass)
        b.settings["calibration"] = cal.used(settings, landing_cov_ref=landing_cov_ref)
        a, c = cal.a, cal.b
    else:
        a, c = es.gain_a, es.gain_b
    b.add(GainHeightEstimator("gain_estimator", b.period, a=a, b=c))
    b.connect("gain_estimator.gain", "adaptive.gain")
    b.main["z_hat_gain"] = "gain_estimator.z_hat"
    b.settings.update({"gain_a": a, "gain_b": c})


PART = PartSpec(name="estimators", table=Estimators, order=80, wire=wire)
