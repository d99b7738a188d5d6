"""``pyco bench master``: the cost of the master's bookkeeping next to the FMU call.

The closed loop (plant FMU + ideal observer + P controller + covariance monitor
+ adaptive gain, T = 0.03 s) is timed against ``fmpy.simulate_fmu`` of the same
FMU stepped the same number of times with a constant input, in the same
process and run.  Each figure is the best of ``repeats`` runs (the machines are
shared and noisy; the best run is the least disturbed one).
"""

from __future__ import annotations

import time

PERIOD = 0.03


def closed_loop_scenario(steps: int) -> dict:
    """Hover at 10 m with an adaptive P loop for ``steps`` control periods."""
    return {
        "run": {"end_time": round(steps * PERIOD, 6), "seed": 1, "name": "bench", "stop_on_touchdown": False},
        "plant": {"fmu": "VerticalQuadrotor", "parameters": {"z0": 10.0, "vz0": 0.0}},
        "observer": {"kind": "ideal", "period": PERIOD, "noise_std": 0.01},
        "controller": {"kind": "P", "gain": 5.0, "theta_ref": 0.0},
        "covariance": {"window": 20, "method": "aligned"},
        "adaptive": {"cov_ref": 0.05, "p": 0.0, "i": 0.0},
    }


def _best(fn, repeats):
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def bench_master(steps: int = 20000, repeats: int = 3) -> dict:
    """Microseconds per control step of pyco and of ``fmpy.simulate_fmu``."""
    import fmpy
    import numpy as np

    from . import scenario as sc

    scn = sc.from_dict(closed_loop_scenario(steps))
    fmu = str(sc.resolve_fmu(scn))
    n_events = []

    def run_pyco():
        r = sc.run(scn)
        assert r.stop_reason == "end_time", r.stop_reason
        n_events.append(len(r))

    stop = steps * PERIOD
    inp = np.array([(0.0, 9.81), (stop, 9.81)], dtype=[("time", float), ("thrust", float)])

    def run_fmpy():
        fmpy.simulate_fmu(
            fmu,
            stop_time=stop,
            output_interval=PERIOD,
            fmi_type="CoSimulation",
            input=inp,
            start_values={"z0": 10.0},
            output=["z", "vz"],
        )

    t_pyco = _best(run_pyco, repeats)
    t_fmpy = _best(run_fmpy, repeats)
    return {
        "steps": steps,
        "pyco_us_per_step": 1e6 * t_pyco / steps,
        "fmpy_us_per_step": 1e6 * t_fmpy / steps,
        "ratio": t_pyco / t_fmpy,
        "events": n_events[-1],
    }
