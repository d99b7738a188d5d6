"""Constants of the physics that Python code needs, each defined once.

The plants' own constants are parameters of the Modelica models (modelica/);
a component that models the same quantity takes its default from here, and the
scenario wiring passes the plant's value.  ``tests/test_layers.py`` checks that
these agree with the start values of the shipped FMUs.
"""

from __future__ import annotations

from typing import Final

#: gravitational acceleration in m/s2 (the plants' parameter ``g``)
G: Final = 9.81
