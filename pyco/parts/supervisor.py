"""``[supervisor]``: hover, landing and final landing on the edge of oscillation."""

from __future__ import annotations

from ..components.fmu_part import FmuAdapter
from ..components.options import Supervisor as SupervisorTable
from ..components.supervisor import FINAL, PHASE_NAMES, Supervisor
from ..events import CONVERGED, PHASE
from .board import Board
from .declare import Codes, FmuSlot, PartSpec, Summary, SummaryField


def wire(b: Board) -> None:
    su, ad = b.scn.supervisor, b.scn.adaptive
    T = b.period
    b.add(
        Supervisor(
            "supervisor",
            T,
            hover_cov_ref=ad.cov_ref,
            epsilon=su.epsilon,
            start_cov=su.start_cov,
            landing=su.landing,
            landing_method=su.landing_method,
            landing_theta_ref=su.landing_theta_ref,
            landing_cov_ref=su.landing_cov_ref,
            ramp_time=su.ramp_time,
            gain_min=su.gain_min,
            min_hover_time=su.min_hover_time,
            hover_i=ad.i,
            landing_i=su.landing_i,
            hold_time=su.hold_time,
            gain_tolerance=su.gain_tolerance,
            theta_tolerance=su.theta_tolerance,
        )
    )
    b.connect("supervisor.cov", "cov.cov")
    # (the supervisor sees the gain one period late: it decides from the previous sample)
    b.connect("supervisor.gain", "adaptive.gain", T)
    b.connect("supervisor.theta", b.loop_measurement, b.delay)
    b.connect("supervisor.z", "plant.z")
    b.connect(f"{b.loop}.theta_ref", "supervisor.theta_ref")
    b.connect("adaptive.cov_ref", "supervisor.cov_ref")
    b.connect("adaptive.i", "supervisor.i")
    b.connect("adaptive.theta_ref", "supervisor.theta_ref")
    b.connect("adaptive.adapt", "supervisor.adapt")
    if b.scn.has("detector"):
        b.connect("supervisor.detected", "detector.detected")
    b.main["phase"] = "supervisor.phase"
    b.settings.update(
        {
            "landing_theta_ref": su.landing_theta_ref,
            "hold_time": su.hold_time,
            "epsilon": su.epsilon,
            "landing_method": su.landing_method,
        }
    )


class SupervisorFmu(FmuAdapter):
    """A user's supervisor FMU: a change of its output ``phase`` is the event ``phase`` (height
    and gain: the inputs z and gain at that sample), the final landing (2) the stop
    ``final_landing``; its extra output ``converged`` rising above 0.5 is the event
    ``converged`` and the stop ``converged`` (needed only without a landing: ``landing = false``)."""

    extra_outputs = ("converged",)

    def __init__(self, replaced):
        super().__init__(replaced)
        self.optional_extras = ("converged",) if replaced.landing else ()

    def reset(self) -> None:
        self.phase, self.converged = 0, False

    def after_step(self, part, t, u, y, extra) -> None:
        phase = int(round(y["phase"]))
        if phase != self.phase:
            self.phase = phase
            name = PHASE_NAMES.get(phase, f"{phase}")
            part.events.append((t, PHASE, {"phase": name, "height": u["z"], "gain": u["gain"]}))
            if phase == FINAL:
                part.stop_request = "final_landing"
        if not self.converged and (extra["converged"] or 0.0) > 0.5:
            self.converged = True
            part.events.append((t, CONVERGED, {"height": u["z"], "gain": u["gain"], "cov": u["cov"]}))
            part.stop_request = "converged"


def _phases_and_convergence(result, s: dict) -> dict:
    """The phases entered, and the convergence of the hover (time, height, gain, cov)."""
    out: dict = {}
    phases = [{"time": e[0], **e[3]} for e in result.events if e[2] == PHASE]
    if phases:
        out["phases"] = phases
    conv = result.event_times(CONVERGED)
    if conv:
        out["converged_time"] = conv[0][0]
        out.update({f"converged_{k}": v for k, v in conv[0][3].items()})
    return out


def _verdict(result, s: dict) -> dict:
    """With a supervisor: whether the hover converged, and the state at the end if it did not."""
    if "phase" not in result.main:
        return {}
    converged = "converged_time" in s or any(p.get("phase") == "landing" for p in s.get("phases", []))
    out: dict = {"converged": converged}
    if not converged and len(result):
        state = {k: result.last(k) for k in ("cov_error", "gain", "z", "vz") if k in result.main}
        out["not_converged"] = {"time": s["end_time"], **state}
    return out


def _lines(s: dict) -> list[str]:
    lines = []
    if "converged_time" in s:
        lines.append(
            f"converged at t = {s['converged_time']:.3f} s, z = {s['converged_height']:.3f} m, "
            f"gain = {s['converged_gain']:.3f}"
        )
    for ph in s.get("phases", []):
        lines.append(
            f"phase {ph['phase']} at t = {ph['time']:.3f} s, z = {ph['height']:.3f} m, gain = {ph['gain']:.3f}"
        )
    return lines


#: its phase (``phase``, ``supervisor.phase``) and whether the covariance loop adapts (``supervisor.adapt``)
CODES = (
    Codes("phase", PHASE_NAMES, "the supervisor's phase", suffix=False),
    Codes("adapt", {0: "gain frozen (the exponential descent)", 1: "the covariance loop adapts the gain"}),
)


PART = PartSpec(
    name="supervisor",
    table=SupervisorTable,
    order=70,
    wire=wire,
    needs=("adaptive",),
    events=(PHASE, CONVERGED),
    summary=(
        Summary(
            _phases_and_convergence,
            (
                SummaryField("phases", "the phases entered: time, phase, height, gain", kind="value", column=False),
                SummaryField("converged_time", "time the hover converged", unit_of="time"),
                SummaryField("converged_height", "true height z where the hover converged", unit_of="z"),
                SummaryField("converged_gain", "gain where the hover converged", unit_of="gain"),
                SummaryField("converged_cov", "covariance where the hover converged", unit_of="cov", column=False),
            ),
            rank=40,
            lines=_lines,
        ),
        Summary(
            _verdict,
            (
                SummaryField("converged", "the hover converged (or the landing started)", kind="bool"),
                SummaryField(
                    "not_converged",
                    "the state at the end of a run whose hover did not converge",
                    kind="value",
                    column=False,
                ),
            ),
            rank=70,
        ),
    ),
    fmu_slots=(FmuSlot("supervisor", adapter=SupervisorFmu),),
    codes=CODES,
)
