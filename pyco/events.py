"""The kinds of discrete events a component reports (``Component.events``), one definition each.

An event is ``(time, kind, details)``; the result, its summary, the plots and
the sweeps read them by these kinds.
"""

from __future__ import annotations

from typing import Final, Literal

#: the oscillation detector fired (details: height, gain, cov, theta)
DETECTION: Final = "detection"
#: the supervisor entered a phase (details: phase, height, gain)
PHASE: Final = "phase"
#: the hover converged (details: height, gain, cov)
CONVERGED: Final = "converged"
#: the run left the envelope of the experiment (details: cause, message, height, vz, gain, z_start,
#: height_limit; pyco.components.envelope)
RUNAWAY: Final = "runaway"

#: every event kind
EventKind = Literal["detection", "phase", "converged", "runaway"]
KINDS: Final = (DETECTION, PHASE, CONVERGED, RUNAWAY)
