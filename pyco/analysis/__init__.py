"""Stability of the fixed-gain optical-flow loop: ZOH-discretized versus continuous.

The plant is linearized from its FMU, the loop ``u = K (theta_ref - theta)`` is
closed around it either as the ZOH-discretized loop at period ``T`` or as the
continuous loop with a Pade-approximated delay, and the gains at which it starts
to oscillate and becomes unstable are found and compared with the paper's
formulas.

Modules, one per responsibility:

``lti``
    ZOH discretization, Pade delay, state-space helpers (:mod:`scipy.signal`).
``linearize``
    The plant FMU linearized at an operating point (:func:`linearize`,
    :func:`plant_at`) into a :class:`LinearPlant`.
``loops``
    :class:`FeedbackLoop` and its two constructors :func:`discrete_loop`,
    :func:`continuous_loop`.
``critical``
    Critical gain of the ZOH loop (:func:`critical_gain_discrete`, the paper's
    :func:`analytic_critical_gain`), onset and instability gains of the
    continuous loop (:func:`continuous_gains`).
``edge``
    The gain-to-height line on the edge of oscillation predicted from the loop
    (:func:`edge_of_oscillation_line`, the slope of the paper's ``z = a K + b``).
``rootlocus``
    :func:`root_locus_map` returning a :class:`RootLocus` (with ``.plot()``), the paper's gain
    grids and their PNGs (:func:`write_root_locus_plots`).
``plots``
    Drawing only: :func:`plot_root_locus` (it imports nothing of ``rootlocus``).

Examples
--------
>>> from pyco.analysis import LinearPlant, critical_gain_discrete
>>> z, vz = 10.0, -0.1
>>> plant = LinearPlant(A=[[0, 1], [0, 0]], B=[[0], [1]], C=[[-vz / z**2, 1 / z]], D=[[0]],
...                     state_names=("z", "vz"))
>>> r = critical_gain_discrete(z, 0.03, vz=vz, plant=plant)
>>> round(r.critical_gain, 6), round(r.analytic_gain, 6)       # 2 z / T
(666.666667, 666.666667)
"""

from .critical import (
    ContinuousStability,
    DiscreteStability,
    analytic_critical_gain,
    continuous_gains,
    critical_gain_discrete,
    first_instability,
)
from .edge import GainHeightLine, edge_of_oscillation_line
from .linearize import (
    ANALYSIS_PARAMETERS,
    AXES,
    LinearPlant,
    ModelExchange,
    OperatingPoint,
    default_fmu,
    drag_parameters,
    linearize,
    plant_at,
)
from .loops import FeedbackLoop, continuous_loop, discrete_loop
from .lti import discretize_zoh, pade, pade_state_space
from .plots import plot_root_locus
from .rootlocus import RootLocus, continuous_root_loci, discrete_root_loci, root_locus_map, write_root_locus_plots

__all__ = [
    "ANALYSIS_PARAMETERS",
    "AXES",
    "ContinuousStability",
    "DiscreteStability",
    "FeedbackLoop",
    "GainHeightLine",
    "LinearPlant",
    "ModelExchange",
    "OperatingPoint",
    "RootLocus",
    "analytic_critical_gain",
    "continuous_gains",
    "continuous_loop",
    "continuous_root_loci",
    "critical_gain_discrete",
    "default_fmu",
    "discrete_loop",
    "discrete_root_loci",
    "discretize_zoh",
    "drag_parameters",
    "edge_of_oscillation_line",
    "first_instability",
    "linearize",
    "pade",
    "pade_state_space",
    "plant_at",
    "plot_root_locus",
    "root_locus_map",
    "write_root_locus_plots",
]
