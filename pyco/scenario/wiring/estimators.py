"""``[estimators]``: the thrust-based and the gain-based height estimates."""

from __future__ import annotations

from ...components.estimators import GainHeightEstimator, ThrustHeightEstimator
from ...errors import ScenarioError
from .board import Board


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
    if b.scn.has("adaptive"):
        b.add(GainHeightEstimator("gain_estimator", T, a=es.gain_a, b=es.gain_b))
        b.connect("gain_estimator.gain", "adaptive.gain")
        b.main["z_hat_gain"] = "gain_estimator.z_hat"
        b.settings.update({"gain_a": es.gain_a, "gain_b": es.gain_b})
