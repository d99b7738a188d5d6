"""Scenarios: the schema of the TOML files, loading, the wiring of each part, running.

* :mod:`pyco.scenario.schema` -- every table and key (type, default, unit, constraint, meaning)
* :mod:`pyco.scenario.load` -- TOML, ``--set`` overrides, validation (every problem at once)
* :mod:`pyco.scenario.wiring` -- one module per table: its components, connections, main signals
* :mod:`pyco.scenario.run` -- build the system, run the master, return the result

Example
-------
>>> from pyco import scenario
>>> scn = scenario.from_dict({"run": {"end_time": 0.3}, "observer": {"period": 0.03},
...                           "controller": {"gain": 5.0, "theta_ref": -0.1}})
>>> result = scenario.run(scn)
>>> result.stop_reason, result.columns()[:6]
('end_time', ['z', 'vz', 'theta_z', 'theta_measured', 'thrust', 'thrust_effective'])
"""

from __future__ import annotations

from .load import Scenario, apply_overrides, from_dict, load, parse_override, read_toml, resolve_fmu, validate
from .run import run


def build(scn):
    """The :class:`~pyco.master.System` of a scenario (see :mod:`pyco.scenario.wiring`)."""
    from .wiring import build as _build

    return _build(scn)


__all__ = [
    "Scenario",
    "apply_overrides",
    "build",
    "from_dict",
    "load",
    "parse_override",
    "read_toml",
    "resolve_fmu",
    "run",
    "validate",
]
