"""docs/adding-a-part.md, run: a part added from a temporary module touches nothing of the repository.

The Python blocks of the page are written, in order, into ``altitude_alarm.py`` in a temporary
folder, its TOML block into the scenario; pyco finds the module once through ``PYCO_PARTS`` and
once through an entry point of a distribution on ``sys.path`` (a ``.dist-info`` folder, as an
installed package has).  The alarm's time is checked against the recorded height (the first
sample of ``plant.z`` at the control instants below the floor), not against the part's own code.
"""

import csv
import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
DOC = ROOT / "docs" / "adding-a-part.md"


def _blocks(lang: str) -> list[str]:
    return re.findall(rf"^```{lang}\n(.*?)^```", DOC.read_text(encoding="utf-8"), flags=re.S | re.M)


def _git_status() -> str | None:
    try:
        out = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=all"], cwd=ROOT, capture_output=True, text=True
        )
    except OSError:
        return None
    return out.stdout if out.returncode == 0 else None


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    """The module and the scenario of the page in a temporary folder."""
    tmp = tmp_path_factory.mktemp("alarm")
    (tmp / "altitude_alarm.py").write_text("\n\n".join(_blocks("python")), encoding="utf-8")
    (toml,) = _blocks("toml")
    (tmp / "landing_alarm.toml").write_text(toml, encoding="utf-8")
    return tmp


def _env(folder, **extra):
    env = {k: v for k, v in os.environ.items() if k not in ("PYCO_PARTS", "PYTHONPATH")}
    env.update(PYTHONPATH=str(folder), **extra)
    return env


def _pyco(folder, *args, **env):
    return subprocess.run(
        [sys.executable, "-m", "pyco", *args], cwd=folder, env=_env(folder, **env), capture_output=True, text=True
    )


def test_the_page_has_the_blocks_the_test_runs():
    assert len(_blocks("python")) == 5 and len(_blocks("toml")) == 1


def test_a_part_from_a_temporary_module_runs_reports_and_plots_and_touches_no_file_of_the_repository(folder):
    before = _git_status()
    r = _pyco(folder, "run", "landing_alarm.toml", "--out", "out", PYCO_PARTS="altitude_alarm")
    assert r.returncode == 0, r.stderr
    s = json.loads((folder / "out" / "summary.json").read_text())
    assert s["settings"]["alarm_floor"] == 2.0
    # the alarm against the recorded height: the first control instant (k T, T = 0.03 s) with z < 2 m
    with open(folder / "out" / "timeseries.csv", newline="") as f:
        rows = [(float(row["time"]), float(row["z"]), float(row["alarm_below"])) for row in csv.DictReader(f)]
    period, ticks = 0.03, 100  # the scenario's observer period, and the master's tick (1/100 s)
    samples = [(t, z) for t, z, _ in rows if round(t * ticks) % round(period * ticks) == 0]
    t_below, z_below = next((t, z) for t, z in samples if z < 2.0)
    assert s["alarm_time"] == pytest.approx(t_below, abs=1e-12)
    assert s["alarm_height"] == pytest.approx(z_below, abs=1e-12)
    assert 0.0 < s["alarm_time"] < s["end_time"]
    # its flag is a column, 0 before and 1 from the alarm on (the height only falls in this landing)
    assert {b for t, _, b in rows if t < t_below} == {0.0} and {b for t, _, b in rows if t > t_below} == {1.0}
    assert f"altitude alarm at t = {s['alarm_time']:.3f} s" in r.stdout
    assert s["units"]["alarm_below"] == "1"
    # its flag's codes are explained (every value written is one of them), and nothing warns
    assert set(s["codes"]["alarm_below"]) == {"0", "1"} >= {str(int(b)) for _, _, b in rows}
    assert s["warnings"] == [] and "pyco: warning" not in r.stderr
    assert (folder / "out" / "plot.png").stat().st_size > 0
    assert _git_status() == before


def test_the_parts_warning_is_reported_when_its_condition_holds(folder):
    r = _pyco(
        folder,
        "run",
        "landing_alarm.toml",
        "--set",
        "alarm.floor=20",
        "--set",
        "run.end_time=0.5",
        "--out",
        "high",
        "--no-plot",
        PYCO_PARTS="altitude_alarm",
    )
    assert r.returncode == 0, r.stderr
    s = json.loads((folder / "high" / "summary.json").read_text())
    with open(folder / "high" / "timeseries.csv", newline="") as f:
        first = next(csv.DictReader(f))
    assert float(first["z"]) < 20.0  # the floor is above the start height (z0 = 10 m) ...
    (warning,) = s["warnings"]  # ... so the alarm was on from the first sample: the part says so
    assert "altitude alarm was on from the first sample" in warning
    assert f"pyco: warning: {warning}" in r.stderr


def test_the_part_found_through_an_entry_point_has_its_event_panel_schema_and_sweep_columns(folder):
    before = _git_status()
    dist = folder / "alarm_plugin-0.1.dist-info"
    dist.mkdir(exist_ok=True)
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: alarm-plugin\nVersion: 0.1\n")
    (dist / "entry_points.txt").write_text("[pyco.parts]\nalarm = altitude_alarm\n")
    script = """
import json, sys
from pyco import scenario
from pyco.parts import all_parts, part
from pyco.plots import plot_result
from pyco.scenario import schema
from pyco.sweep import NUMERIC_FIELDS, SUMMARY_FIELDS
result = scenario.run(scenario.load("landing_alarm.toml"))
drawn = plot_result(result)
alarm = [e[0] for e in result.events if e[2] == "altitude_alarm"]
top = drawn.axes[0, 0]
print(json.dumps({
    "alarm": alarm,
    "legend": [t.get_text() for t in drawn.legends[0].get_texts()],
    "vlines": [(ln.get_xdata()[0], ln.get_color()) for ln in top.get_lines() if ln not in drawn.lines[0, 0]],
    "codes": result.summary()["codes"].get("alarm_below"),
    "events": sorted({e[2] for e in result.events}),
    "declared": [str(k) for k in part("alarm").events],
    "panels": [p.name for p in drawn.panels],
    "columns": list(SUMMARY_FIELDS), "numeric": list(NUMERIC_FIELDS),
    "documented": "## `[alarm]`" in schema.markdown(all_parts()),
    "codes_documented": "`below` and every column ending in `_below`" in schema.markdown(all_parts()),
    "repository_doc": schema.markdown() == open(sys.argv[1], encoding="utf-8").read(),
}))
"""
    r = subprocess.run(
        [sys.executable, "-c", script, str(ROOT / "docs" / "scenarios.md")],
        cwd=folder,
        env=_env(folder),
        capture_output=True,
        text=True,
    )
    dist.joinpath("entry_points.txt").unlink()
    assert r.returncode == 0, r.stderr
    got = json.loads(r.stdout.splitlines()[-1])
    assert "altitude_alarm" in got["events"] and got["declared"] == ["altitude_alarm"]
    assert got["panels"][-1] == "alarm" and "height" in got["panels"]
    assert got["columns"][-2:] == ["alarm_time", "alarm_height"] and "alarm_time" in got["numeric"]
    # its event is a line in the plot where it happened, named once in the legend of the top panel
    (t_alarm,) = got["alarm"]
    assert [t for t, color in got["vlines"] if color == "tab:purple"] == [t_alarm]
    assert f"altitude alarm at t = {t_alarm:.2f} s" in got["legend"]
    assert set(got["codes"]) == {"0", "1"}
    # documented with every part found; the repository's docs/scenarios.md (built-in parts) unchanged by it
    assert got["documented"] and got["codes_documented"] and got["repository_doc"]
    assert _git_status() == before


def test_a_bad_value_of_the_new_table_is_the_one_line_error_of_the_page(folder):
    bad = (folder / "landing_alarm.toml").read_text().replace("floor = 2.0", "floor = -1")
    (folder / "bad_alarm.toml").write_text(bad)
    r = _pyco(folder, "run", "bad_alarm.toml", "--out", "bad", PYCO_PARTS="altitude_alarm")
    assert r.returncode == 2
    (expected,) = [b for b in _blocks("console") if b.startswith("pyco: error")]
    assert r.stderr.strip() == expected.strip().replace("landing_alarm.toml", "bad_alarm.toml")
    assert not (folder / "bad").exists()


def test_a_sweep_of_the_new_key_has_the_parts_columns(folder):
    sweep = (folder / "landing_alarm.toml").read_text() + '\n[sweep]\n"alarm.floor" = [1.0, 3.0]\n'
    (folder / "sweep_alarm.toml").write_text(sweep)
    r = _pyco(folder, "sweep", "sweep_alarm.toml", "--out", "sweep", "--jobs", "1", PYCO_PARTS="altitude_alarm")
    assert r.returncode == 0, r.stderr
    with open(folder / "sweep" / "sweep.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert [float(r["alarm.floor"]) for r in rows] == [1.0, 3.0]
    # a higher floor is crossed earlier in a descent
    times = [float(r["alarm_time"]) for r in rows]
    assert times[1] < times[0]
