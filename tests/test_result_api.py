"""A result as python-control hands one out: ``plot(ax=...)`` through matplotlib's object API
returning its artists, ``to_pandas()``, units by short and full names; and the units beside
``sweep.csv`` (in ``sweep.json``) and in ``fit.json``.

References from elsewhere: the units of the plant's outputs are read from the FMU's model
description; the plotted curves are compared with the result's own arrays; the DataFrame with
``timeseries.csv`` read back by pandas; the units of a fit's slope are derived by hand.
"""

from __future__ import annotations

import io
import json
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from pyco import scenario as sc
from pyco.fmu import read_description
from pyco.paths import fmu_path, scenario_path

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def run():
    return sc.run(sc.load(scenario_path("edge_landing"), ["run.end_time=3.0"]))


def _fmu_unit(name: str) -> str:
    var = next(v for v in read_description(fmu_path("VerticalQuadrotor", 2)).modelVariables if v.name == name)
    return var.unit or (var.declaredType.unit if var.declaredType else "")


# --------------------------------------------------------------------------- plot
def test_plot_into_the_users_axes_under_an_svg_backend_keeps_it_and_returns_the_curves(tmp_path):
    """In a fresh process whose backend is svg (what a user may have chosen): drawing into the
    user's axes, into a new figure and into a file leaves the backend svg and pyplot's figures
    as they were, and the returned curves hold the result's arrays."""
    code = textwrap.dedent(
        f"""
        import matplotlib
        matplotlib.use("svg")
        import matplotlib.pyplot as plt
        import numpy as np
        from pyco import scenario as sc
        from pyco.paths import scenario_path

        r = sc.run(sc.load(scenario_path("edge_landing"), ["run.end_time=3.0"]))
        fig, axes = plt.subplots(2, 1)
        p = r.plot(axes, panels=["height", "gain"])
        assert matplotlib.get_backend() == "svg", matplotlib.get_backend()
        assert p.figure is fig and p.axes.shape == (2, 1) and [s.name for s in p.panels] == ["height", "gain"]
        z, gain = p.lines[0, 0][0], p.lines[1, 0][0]
        assert np.array_equal(z.get_xdata(), r.time) and np.array_equal(z.get_ydata(), r["z"])
        assert np.array_equal(gain.get_ydata(), r["gain"])
        assert z.axes is axes[0] and gain.axes is axes[1] and axes[0].get_ylabel() == "height z [m]"
        fig.savefig({str(tmp_path / "user.svg")!r})  # the user's figure is still svg's
        figures = plt.get_fignums()
        new = r.plot(path={str(tmp_path / "new.png")!r})
        assert matplotlib.get_backend() == "svg" and plt.get_fignums() == figures
        assert type(new.figure.canvas).__name__ == "FigureCanvasAgg"
        print("OK", len(new.panels), new.axes.shape)
        """
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith("OK")
    assert (tmp_path / "user.svg").read_text().lstrip().startswith("<?xml")
    assert (tmp_path / "new.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_the_returned_artists_are_the_drawn_signals_panel_by_panel(run):
    from matplotlib.figure import Figure

    p = run.plot()
    assert p.axes.shape == (len(p.panels), 1)  # no detection in 3 s: no zoom column
    for row, shown in enumerate(p.panels):
        assert list(p.axes[row, 0].get_lines()[: len(shown.lines)]) == p.lines[row, 0]
        masked = {ln.signal for ln in shown.panel.lines if ln.valid is not None}
        for line, s in zip(p.lines[row, 0], shown.lines, strict=True):
            y = np.asarray(run[s.signal], float)
            drawn = np.asarray(line.get_ydata(), float)
            assert np.array_equal(line.get_xdata(), run.time)
            if s.signal in masked:  # an estimate is drawn only where it is valid (NaN elsewhere)
                where = np.isfinite(drawn)
                assert np.array_equal(drawn[where], y[where])
            else:
                assert np.array_equal(drawn, y, equal_nan=True), s.signal
    assert p.panel("gain") == [s.name for s in p.panels].index("gain")
    one = Figure().add_subplot()
    q = run.plot(one, panels=["gain"])
    assert q.lines[0, 0][0].axes is one and np.array_equal(q.lines[0, 0][0].get_ydata(), run["gain"])


def test_axes_that_do_not_fit_the_panels_are_refused(run):
    from matplotlib.figure import Figure

    one = Figure().add_subplot()
    n = len(run.plot().panels)
    with pytest.raises(ValueError, match=rf"1 axes given for {n} panels \(height, "):
        run.plot(one)
    with pytest.raises(ValueError, match=r"no panel 'tracked' for this result; it has height, "):
        run.plot(one, panels=["tracked"])
    with pytest.raises(TypeError, match="to write a file, pass path="):
        run.plot("plot.png")


# --------------------------------------------------------------------------- units and pandas
def test_units_by_short_and_full_names_are_the_fmus(run):
    for short in ("z", "vz"):
        unit = _fmu_unit(short)
        assert unit  # the FMU declares it
        assert run.unit(short) == run.unit(f"plant.{short}") == run.units[short] == run.units[f"plant.{short}"] == unit
    assert run.units["time"] == "s" and run.units["theta_z"] == "1/s"  # v_z / z: (m/s) / m
    assert "z" in run.units and "plant.z" in list(run.units) and "z" not in list(run.units)
    with pytest.raises(KeyError):
        run.units["no_such_signal"]
    assert run.unit("no_such_signal") == ""
    for target, source in run.aliases.items():  # a connection's target has its source's unit
        assert run.units[target] == run.units[source]


def test_to_pandas_is_the_time_series_with_its_units(run):
    pd = pytest.importorskip("pandas")
    df = run.to_pandas()
    csv = pd.read_csv(io.StringIO(run.to_csv()))
    assert list(df.columns) == list(csv.columns) == ["time", *run.columns()]
    assert len(set(df.columns)) == len(df.columns)  # one column per signal
    pd.testing.assert_frame_equal(df, csv, check_exact=True)
    assert df.attrs["units"] == run.summary()["units"]
    assert df.attrs["units"]["z"] == _fmu_unit("z") and df.attrs["units"]["time"] == "s"
    assert df["z"].attrs["units"]["z"] == _fmu_unit("z")


# --------------------------------------------------------------------------- sweeps
SWEEP = """
[run]
end_time = 40.0
[plant]
fmu = "VerticalQuadrotor"
parameters = {z0 = 6.0, vz0 = -1.0}
[observer]
period = 0.03
delay = 0.15
[controller]
gain = 20.0
theta_ref = -0.2
[covariance]
[detector]
[sweep]
"controller.gain" = [15.0, 40.0]
"plant.parameters.z0" = [5.0, 6.0]
fit = {x = "detection_gain", y = "detection_height"}
"""


def test_sweep_csv_and_fit_json_carry_their_units_and_a_resumed_sweep_keeps_them(tmp_path):
    from pyco.scenario.schema import TABLES
    from pyco.sweep import run_sweep

    scenario = tmp_path / "sweep.toml"
    scenario.write_text(SWEEP)
    out = tmp_path / "out"
    first = run_sweep(scenario, out, jobs=1, progress=False)
    units = json.loads((out / "sweep.json").read_text())["units"]
    header = (out / "sweep.csv").read_text().splitlines()[0].split(",")
    assert list(units) == header  # every column of sweep.csv, in its order
    assert units["controller.gain"] == TABLES["controller"].specs()["gain"].unit == "m/s"  # the schema's
    assert units["plant.parameters.z0"] == _fmu_unit("z0") == "m"
    for row in first["rows"]:  # the summary fields have the units of the signals they report
        su = json.loads((out / "runs" / row["run_id"] / "summary.json").read_text())["units"]
        assert (units["detection_height"], units["final_height"]) == (su["z"], su["z"])
        assert (units["detection_gain"], units["final_gain"], units["final_cov"]) == (su["gain"], su["gain"], su["cov"])
        assert units["end_time"] == units["detection_time"] == su["time"] == "s"
    assert units["stop_reason"] == units["run_id"] == units["error"] == ""
    assert "_units" not in first["rows"][0]
    fit = json.loads((out / "fit.json").read_text())
    assert fit["n"] == 4
    # z = a K + b with z in m and K in m/s: a in m / (m/s) = s, b and the errors in m
    assert fit["units"] == {"x": "m/s", "y": "m", "a": "s", "b": "m", "mae": "m", "median_ae": "m", "n": "1"}
    again = run_sweep(scenario, out, jobs=1, progress=False)  # resumed: the units from the runs' summaries
    assert again["skipped"] == 4
    assert json.loads((out / "sweep.json").read_text())["units"] == units
    assert json.loads((out / "fit.json").read_text())["units"] == fit["units"]


def test_a_column_the_runs_disagree_on_has_no_unit_and_says_why(tmp_path):
    from pyco.sweep import plan_sweep, table_units

    scenario = tmp_path / "sweep.toml"
    scenario.write_text(SWEEP)
    plan = plan_sweep(scenario)
    units, mixed = table_units(plan, [{"final_cov": "N/s"}, {"final_cov": "N/s"}, {"final_cov": "m/s2"}, {}])
    assert units["final_cov"] is None and mixed == {"final_cov": {"N/s": 2, "m/s2": 1}}
    assert units["final_height"] == ""  # no run reported it


@pytest.mark.parametrize(
    "num, den, unit",
    [
        ("m", "m/s", "s"),  # height over the vertical gain
        ("m", "m", "1"),  # height over the velocity loop's gain (in m)
        ("m/s", "s", "m/s2"),
        ("N/s", "1/s", "N"),
        ("m", "1", "m"),
        ("1/s2", "m/s", "1/(s*m)"),
        ("m", "s/N", "m*N/s"),
    ],
)
def test_the_unit_of_a_ratio(num, den, unit):
    from pyco.sweep import ratio_unit

    assert ratio_unit(num, den) == unit
