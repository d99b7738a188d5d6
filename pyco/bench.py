"""``pyco bench master``: the master next to FMPy, in the same process and run.

The closed loop (plant FMU + ideal observer + P controller + covariance monitor
+ adaptive gain, T = 0.03 s) is run three ways:

* the project's master (:func:`pyco.scenario.run` of :func:`closed_loop_scenario`);
* ``fmpy.simulate_fmu`` of the same FMU stepped the same number of times with a
  constant input (FMPy's own loop and recorder: the floor of any Python master);
* :func:`plain_fmpy_loop`, the same closed loop written as a user of FMPy would
  write it: the FMU stepped through FMPy's public API, the observer, the
  covariance window, the adaptive gain and the P controller inline, a row
  recorded per step.

Each figure is the best of ``repeats`` runs, the three taken in turn (the
machines are shared and noisy; the best run is the least disturbed one).
"""

from __future__ import annotations

import shutil
import time
from collections import deque

PERIOD = 0.03
#: the bench's loop
Z0, GAIN, NOISE_STD, WINDOW, COV_REF, SEED = 10.0, 5.0, 0.01, 20, 0.05, 1


def closed_loop_scenario(steps: int) -> dict:
    """Hover at 10 m with an adaptive P loop for ``steps`` control periods."""
    return {
        "run": {"end_time": round(steps * PERIOD, 6), "seed": SEED, "name": "bench", "stop_on_touchdown": False},
        "plant": {"fmu": "VerticalQuadrotor", "parameters": {"z0": Z0, "vz0": 0.0}},
        "observer": {"kind": "ideal", "period": PERIOD, "noise_std": NOISE_STD},
        "controller": {"kind": "P", "gain": GAIN, "theta_ref": 0.0},
        "covariance": {"window": WINDOW, "method": "aligned"},
        "adaptive": {"cov_ref": COV_REF, "p": 0.0, "i": 0.0},
    }


def plain_fmpy_loop(fmu: str, steps: int, *, p: float = 0.0, i: float = 0.0) -> list:
    """The bench's closed loop as a plain FMPy loop; the rows ``(t, z, vz, theta, thrust, gain, cov)``.

    The loop of the scenario above: theta = vz/z + noise, each thrust paired
    with the theta of the next period, cov over the last ``WINDOW`` pairs (0
    until full), the adaptive gain ``K = K'(1 + p e)``, ``K' <- K'(1 + i e)``
    with ``e = cov_ref - cov``, and ``thrust = m (g + K (0 - theta))``.
    """
    import fmpy
    import numpy as np
    from fmpy.fmi2 import FMU2Slave

    md = fmpy.read_model_description(fmu)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    start = {v.name: v.start for v in md.modelVariables}
    m, g = float(start["m"]), float(start["g"])
    folder = fmpy.extract(fmu)
    slave = FMU2Slave(
        guid=md.guid, unzipDirectory=folder, modelIdentifier=md.coSimulation.modelIdentifier, instanceName="plain"
    )
    try:
        slave.instantiate()
        slave.setupExperiment(startTime=0.0)
        slave.setReal([vr["z0"], vr["vz0"]], [Z0, 0.0])
        slave.enterInitializationMode()
        slave.exitInitializationMode()
        rng = np.random.default_rng(np.random.SeedSequence([SEED, 1]).generate_state(1)[0])
        noise = (rng.standard_normal(steps + 1) * NOISE_STD).tolist()
        out_vrs, in_vrs = [vr["z"], vr["vz"]], [vr["thrust"]]
        xs: deque = deque(maxlen=WINDOW)
        ys: deque = deque(maxlen=WINDOW)
        gain_state, last_thrust, rows = GAIN, None, []
        for k in range(steps + 1):
            t = k * PERIOD
            z, vz = slave.getReal(out_vrs)
            theta = vz / z + noise[k]
            if last_thrust is not None:
                xs.append(last_thrust)
                ys.append(theta)
            cov = 0.0
            if len(xs) == WINDOW:
                mx, my = sum(xs) / WINDOW, sum(ys) / WINDOW
                cov = sum((x - mx) * (y - my) for x, y in zip(xs, ys, strict=True)) / (WINDOW - 1)
            e = COV_REF - cov
            gain = gain_state + p * gain_state * e
            gain_state += i * gain_state * e
            thrust = m * (g + gain * (0.0 - theta))
            rows.append((t, z, vz, theta, thrust, gain, cov))
            if k == steps:
                break
            slave.setReal(in_vrs, [thrust])
            slave.doStep(currentCommunicationPoint=t, communicationStepSize=PERIOD)
            last_thrust = thrust
        slave.terminate()
    finally:
        slave.freeInstance()
        shutil.rmtree(folder, ignore_errors=True)
    return rows


def bench_master(steps: int = 20000, repeats: int = 5) -> dict:
    """Microseconds per control step of the master, of ``simulate_fmu`` and of the plain loop; the ratios."""
    import fmpy
    import numpy as np

    from . import scenario as sc

    scn = sc.from_dict(closed_loop_scenario(steps))
    fmu = str(sc.resolve_fmu(scn))
    stop = steps * PERIOD
    start = {v.name: v.start for v in fmpy.read_model_description(fmu).modelVariables}
    hover = float(start["m"]) * float(start["g"])  # the constant input: the hover thrust m g
    inp = np.array([(0.0, hover), (stop, hover)], dtype=[("time", float), ("thrust", float)])
    finals = {}

    def run_pyco():
        r = sc.run(scn)
        assert r.stop_reason == "end_time", r.stop_reason
        finals["pyco"] = (len(r), float(r["z"][-1]))

    def run_fmpy():
        fmpy.simulate_fmu(
            fmu,
            stop_time=stop,
            output_interval=PERIOD,
            fmi_type="CoSimulation",
            input=inp,
            start_values={"z0": Z0},
            output=["z", "vz"],
        )

    def run_plain():
        rows = plain_fmpy_loop(fmu, steps)
        finals["plain"] = (len(rows), rows[-1][1])

    best = {"pyco": float("inf"), "fmpy": float("inf"), "plain": float("inf")}
    for _ in range(repeats):
        for name, fn in (("pyco", run_pyco), ("fmpy", run_fmpy), ("plain", run_plain)):
            t0 = time.perf_counter()
            fn()
            best[name] = min(best[name], time.perf_counter() - t0)
    return {
        "steps": steps,
        "pyco_us_per_step": 1e6 * best["pyco"] / steps,
        "fmpy_us_per_step": 1e6 * best["fmpy"] / steps,
        "plain_us_per_step": 1e6 * best["plain"] / steps,
        "ratio": best["pyco"] / best["fmpy"],
        "ratio_plain": best["pyco"] / best["plain"],
        "events": finals["pyco"][0],
        "final_z": {"pyco": finals["pyco"][1], "plain": finals["plain"][1]},
    }


# --------------------------------------------------------------------------- recorder memory
def record_child(end_time: float, out: str, stream: bool) -> None:
    """Run the bench's hover (:func:`closed_loop_scenario`) to ``end_time``, write ``timeseries.csv``
    and ``summary.json`` into ``out`` as ``pyco run --no-plot`` does (staged, ``summary.json`` last:
    :func:`pyco.runfolder.write_run`), print ``rows stop_reason peak_rss_kib``
    (run in a fresh process by :func:`bench_recorder`)."""
    import resource

    from . import scenario as sc
    from .recorder import Recorder
    from .runfolder import write_run

    raw = closed_loop_scenario(1)
    raw["run"]["end_time"] = end_time
    result = sc.run(sc.from_dict(raw), recorder=Recorder(stream=stream))
    write_run(result, out, plot=False)
    print(len(result), result.stop_reason, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)


def _child(end_time: float, out, stream: bool) -> dict:
    import subprocess
    import sys

    code = f"from pyco.bench import record_child; record_child({end_time!r}, {str(out)!r}, {stream!r})"
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=False)
    if p.returncode != 0:
        raise RuntimeError(f"the recording run failed: {p.stderr.strip().splitlines()[-1:]}")
    rows, stop, peak = p.stdout.split()[-3:]
    return {"rows": int(rows), "stop_reason": stop, "peak_mib": int(peak) / 1024}


def _same_file(a, b, chunk: int = 1 << 24) -> bool:
    with open(a, "rb") as fa, open(b, "rb") as fb:
        while True:
            x, y = fa.read(chunk), fb.read(chunk)
            if x != y:
                return False
            if not x:
                return True


def bench_recorder(hours: float = 24.0, short: float = 3.0, *, compare: bool = True) -> dict:
    """Peak memory of the bench's hover (T = 0.03 s, every signal recorded) streamed to its files for
    ``hours`` simulated hours and for ``short`` seconds, each in a fresh process; with ``compare``,
    the long run's files against those of the in-memory recorder."""
    import tempfile
    from pathlib import Path

    with tempfile.TemporaryDirectory(prefix="pyco-bench-recorder-") as tmp:
        tmp_path = Path(tmp)
        res = {
            "short": {"end_time": short, **_child(short, tmp_path / "short", True)},
            "long": {"end_time": hours * 3600.0, **_child(hours * 3600.0, tmp_path / "long", True)},
        }
        if compare:
            res["in_memory"] = {"end_time": hours * 3600.0, **_child(hours * 3600.0, tmp_path / "mem", False)}
            res["files_equal"] = {
                name: _same_file(tmp_path / "long" / name, tmp_path / "mem" / name)
                for name in ("timeseries.csv", "summary.json")
            }
    res["difference_mib"] = res["long"]["peak_mib"] - res["short"]["peak_mib"]
    return res
