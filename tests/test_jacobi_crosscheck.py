"""Issue 15 item 4: pyco's master, libcosim and FMPy on the same Jacobi loop.

``pyco run --set run.exchange="jacobi"`` against libcosim's run of the ``--timing jacobi`` export
and FMPy's ``simulate_ssp`` of it, plant z over the run, for ``fixed_gain_landing`` (up to pyco's
detection), ``hover_adaptive`` and ``edge_landing`` (over the adaptive gain's first 30 s).

FMPy 0.3.32 sets every connected input to 0 before its first step (docs/ssp.md, "FMPy's start");
pyco and libcosim pass on the outputs of the initialization. As in tests/test_ssp_export.py, FMPy
is compared with libcosim given that same zero start (an override of libcosim's first step), and
pyco with libcosim from its own start: libcosim is the bridge, each comparison to 1e-9 m.

Also the measured distance of pyco's default exchange to the Jacobi one (docs/ssp.md, Semantics).
"""

from __future__ import annotations

import numpy as np
import pytest
from test_ssp_export import _base_step, _export_here, _libcosim

from pyco import scenario
from pyco.export.ssp import fmpy_parameters
from pyco.paths import scenario_path

JACOBI = 'run.exchange="jacobi"'
#: the end time of each comparison: fixed_gain_landing runs to its detection (pyco stops there)
END = {"fixed_gain_landing": None, "hover_adaptive": 30.0, "edge_landing": 30.0}


def _pyco_jacobi(name):
    overrides = [JACOBI] + ([] if END[name] is None else [f"run.end_time={END[name]}"])
    return scenario.run(scenario.load(scenario_path(name), overrides))


@pytest.mark.parametrize("name", sorted(END))
def test_pyco_libcosim_and_fmpy_run_the_same_jacobi_loop(tmp_path, name):
    from fmpy.ssp.simulation import simulate_ssp

    result = _pyco_jacobi(name)
    assert result.metadata["exchange"] == "jacobi"
    ticks = int(round(result.time[-1] * 100))
    assert result.time[-1] == pytest.approx(ticks / 100, abs=1e-12)
    summary = result.summary()
    if name == "fixed_gain_landing":
        assert summary["stop_reason"] == "detector"  # the run includes the detection
    else:  # the adaptive gain acts: it has moved well away from its start
        assert summary["stop_reason"] == "end_time"
        gain = np.asarray(result["gain"])
        assert np.max(np.abs(gain - gain[0])) > 0.2 * abs(gain[0])
    ssp = _export_here(tmp_path, name, timing="jacobi")
    z_pyco = np.asarray(result["z"])[1 : ticks + 1]  # at t_1 .. t_n
    z_lc = _libcosim(ssp, ticks, ["plant.z"])[:, 0]  # after each step: t_1 .. t_n
    z_lc0 = _libcosim(ssp, ticks, ["plant.z"], zero_start=True)[:, 0]
    res = simulate_ssp(str(ssp), stop_time=ticks * 0.01, step_size=0.01, parameter_set=fmpy_parameters(ssp))
    z_fmpy = res["plant.z"][:ticks]
    d_lc, d_fmpy = np.max(np.abs(z_pyco - z_lc)), np.abs(z_fmpy - z_lc0)
    # FMPy's clock: t += h (it drifts from k h) and a constant h; libcosim's: k h from integer
    # nanoseconds, each step h_k = t_{k+1} - t_k, as pyco's. The steps differ by an ulp; the fixed
    # gain's growing oscillation amplifies that in its last seconds before the detection
    early = ticks - (200 if name == "fixed_gain_landing" else 0)
    print(
        f"{name} over {ticks / 100:g} s: pyco jacobi vs libcosim max |dz| = {d_lc:.2e} m; "
        f"FMPy vs libcosim from FMPy's zero start {np.max(d_fmpy):.2e} m "
        f"({np.max(d_fmpy[:early]):.2e} m up to {early / 100:g} s)"
    )
    if name == "fixed_gain_landing":  # libcosim detects where pyco does, one base step later
        rows = _libcosim(ssp, ticks + 1, ["detector.detected", "detector.detection_height"])
        k = int(np.argmax(rows[:, 0] > 0.5))
        assert k == ticks  # after the step from pyco's detection sample
        assert rows[k, 1] == pytest.approx(summary["detection_height"], abs=1e-9)
    assert d_lc < 1e-9
    assert np.max(d_fmpy[:early]) < 1e-9
    assert np.max(d_fmpy) < 1e-6  # issue 15's bound of FMPy against libcosim over a whole run


def test_the_default_exchange_against_the_jacobi_one():
    """The numbers of docs/ssp.md's semantics: pyco's default exchange against its Jacobi one,
    the detection height of fixed_gain_landing and the hover gain of hover_adaptive after 60 s.
    The mechanism, asserted: the Jacobi exchange delivers every zero-delay link one tick late and
    every sampled link one period late, so the loop's delay is longer; the fixed gain oscillates
    higher up (the paper's height proportional to the delay). The hover gain after 60 s stays
    within issue 15's 5 %."""
    out = {}
    for exchange in ("pyco", "jacobi"):
        fixed = scenario.run(scenario.load(scenario_path("fixed_gain_landing"), [f'run.exchange="{exchange}"']))
        assert fixed.summary()["stop_reason"] == "detector"
        hover = scenario.run(
            scenario.load(scenario_path("hover_adaptive"), [f'run.exchange="{exchange}"', "run.end_time=60.0"])
        )
        assert hover.time[-1] == pytest.approx(60.0)
        out[exchange] = fixed.summary()["detection_height"], float(np.asarray(hover["gain"])[-1])
    (hp, gp), (hj, gj) = out["pyco"], out["jacobi"]
    print(
        f"fixed_gain_landing detection height: pyco {hp:.4f} m, jacobi {hj:.4f} m ({100 * (hj / hp - 1):+.1f} %); "
        f"hover_adaptive gain after 60 s: pyco {gp:.3f}, jacobi {gj:.3f} ({100 * (gj / gp - 1):+.1f} %)"
    )
    assert hj > hp
    assert gj == pytest.approx(gp, rel=0.05)


def _fmpy_with_an_integer_clock(ssp, ticks, per_second, parameter_set):
    """FMPy's ``simulate_ssp`` loop, built from FMPy's own SSP functions, with one change: the
    clock is ``t_k = k / N`` and each step ``t_{k+1} - t_k`` (libcosim's clock), where FMPy's
    advances ``t += h`` with a constant ``h``. Plant z after each step."""
    import shutil

    from fmpy import extract
    from fmpy.ssp.simulation import (
        add_path,
        do_step,
        find_components,
        find_connectors,
        free_fmu,
        get_connections,
        instantiate_fmu,
        read_ssd,
    )

    ssd = read_ssd(str(ssp))
    add_path(ssd.system)
    components = find_components(ssd.system)
    connectors = find_connectors(ssd.system)
    connections = get_connections(ssd.system)
    unzipdir = extract(str(ssp))
    for connector in connectors:
        connector.value = 0.0  # FMPy's start
    try:
        for component in components:
            instantiate_fmu(component, unzipdir, 0.0, ticks / per_second, parameter_set)
        plant = next(c for c in connectors if c.parent.name == "plant" and c.name == "z")
        zs = []
        for k in range(ticks):
            t, t1 = k / per_second, (k + 1) / per_second
            for component in components:
                do_step(component, t, t1 - t)
            for start, end in connections:
                end.value = start.value
            zs.append(plant.value)
    finally:
        for component in components:
            free_fmu(component)
        shutil.rmtree(unzipdir, ignore_errors=True)
    return np.array(zs)


@pytest.mark.parametrize("timing", ["jacobi", "pyco"])
def test_fmpy_with_libcosims_clock_equals_libcosim_over_the_whole_landing(tmp_path, timing):
    """The mechanism of the differences above 1e-9 m between FMPy's simulate_ssp and libcosim given
    FMPy's start, fixed_gain_landing: FMPy's clock. The same FMPy loop with the clock k / N
    (libcosim's, pyco's) equals libcosim over the whole landing: the jacobi export at the 10 ms
    tick up to pyco's Jacobi detection, and the pyco timing at base step 1 ms (
    ten times the steps, so ten times the additions t += h) up to past FMPy's detection."""
    from fmpy.ssp.simulation import simulate_ssp

    ssp = _export_here(tmp_path, "fixed_gain_landing", timing=timing, base_step=None if timing == "jacobi" else 0.001)
    per_second = round(1.0 / _base_step(ssp))
    if timing == "jacobi":
        steps = int(round(_pyco_jacobi("fixed_gain_landing").time[-1] * per_second))
    else:  # past the detection from FMPy's start (16.59 s, tests/test_readme_snippets.py)
        steps = 17 * per_second
    params = fmpy_parameters(ssp)
    z_lc0 = _libcosim(ssp, steps, ["plant.z"], zero_start=True)[:, 0]
    z_int = _fmpy_with_an_integer_clock(ssp, steps, per_second, params)
    h = 1.0 / per_second
    z_fmpy = simulate_ssp(str(ssp), stop_time=steps * h, step_size=h, parameter_set=params)["plant.z"][:steps]
    d_int, d_fmpy = np.max(np.abs(z_int - z_lc0)), np.max(np.abs(z_fmpy - z_lc0))
    print(
        f"fixed_gain_landing, --timing {timing}, base step {h:g} s, over {steps * h:g} s: FMPy loop with the "
        f"clock k/N vs libcosim {d_int:.2e} m, FMPy's simulate_ssp (t += h) vs libcosim {d_fmpy:.2e} m"
    )
    assert d_int < 1e-12
    assert d_fmpy > 10 * d_int  # the clock is the difference
