"""pyco: Modelica/FMU co-simulation for optical-flow landing research.

The plant (vertical and planar quadrotor) lives in Modelica under ``modelica/``
and is exported as standard FMUs (``fmus/``) by ``pyco build``.  The Python
co-simulation master (:mod:`pyco.master`) steps a plant FMU together with the
discrete components of :mod:`pyco.components` at their true periods and delays.
"""

from ._version import __version__

__all__ = ["__version__"]
