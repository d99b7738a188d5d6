"""The paper's vertical plant as another tool would export it: pythonfmu, foreign names.

m der(vz) = thrust_effective - m g + f_D, f_D = 1/2 rho C_D A (v_wind - vz)|v_wind - vz|,
der(z) = vz, thrust_effective = max(thrust, 0) (modelica/QuadrotorOF/VerticalQuadrotor.mo with
no propeller efficiency loss and a constant wind), written here from the paper's equations,
not from pyco's code.  Names: input F_thrust; outputs altitude, climb_rate, accel;
parameters mass, gravity, air_density, drag_coefficient, area, wind, h0, v0.  Each
communication step is integrated by classical Runge-Kutta (RK4) in substeps of at most
MAX_SUBSTEP seconds, fine enough that the integration error is far below the comparison's 1 mm.
"""

import math

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real

#: the longest RK4 substep, s
MAX_SUBSTEP = 1e-3


class ForeignPlant(Fmi2Slave):
    author = "pyco tests"
    description = "Vertical point mass with quadratic drag under foreign names (pythonfmu)"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.mass = 1.0
        self.gravity = 9.81
        self.air_density = 1.204
        self.drag_coefficient = 0.25
        self.area = 0.25
        self.wind = 0.0
        self.h0 = 10.0
        self.v0 = 0.0
        self.F_thrust = 0.0
        self.altitude = self.h0
        self.climb_rate = self.v0
        self.accel = 0.0
        for name in ("mass", "gravity", "air_density", "drag_coefficient", "area", "wind", "h0", "v0"):
            self.register_variable(Real(name, causality=Fmi2Causality.parameter, variability=Fmi2Variability.tunable))
        self.register_variable(Real("F_thrust", causality=Fmi2Causality.input))
        for name in ("altitude", "climb_rate", "accel"):
            self.register_variable(Real(name, causality=Fmi2Causality.output))

    def _acceleration(self, vz):
        v_air = self.wind - vz
        drag = 0.5 * self.air_density * self.drag_coefficient * self.area * v_air * abs(v_air)
        return (max(self.F_thrust, 0.0) + drag) / self.mass - self.gravity

    def exit_initialization_mode(self):
        self.altitude, self.climb_rate = self.h0, self.v0
        self.accel = self._acceleration(self.v0)

    def do_step(self, current_time, step_size):
        n = max(1, math.ceil(step_size / MAX_SUBSTEP - 1e-9))
        h = step_size / n
        z, v = self.altitude, self.climb_rate
        for _ in range(n):
            k1z, k1v = v, self._acceleration(v)
            k2z, k2v = v + 0.5 * h * k1v, self._acceleration(v + 0.5 * h * k1v)
            k3z, k3v = v + 0.5 * h * k2v, self._acceleration(v + 0.5 * h * k2v)
            k4z, k4v = v + h * k3v, self._acceleration(v + h * k3v)
            z += h / 6.0 * (k1z + 2 * k2z + 2 * k3z + k4z)
            v += h / 6.0 * (k1v + 2 * k2v + 2 * k3v + k4v)
        self.altitude, self.climb_rate = z, v
        self.accel = self._acceleration(v)
        return True
