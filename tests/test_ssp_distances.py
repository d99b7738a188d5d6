"""docs/ssp.md's table of the distance between `pyco run` and libcosim for every shipped scenario
that exports (issue 25): regenerated here and compared with the table in the docs.

For each shipped scenario with the ideal observer, over its first DURATION seconds: the default
export stepped by libcosim, the plant's height after each base step interpolated (linearly) at
pyco's sample times, against `pyco run`'s height there; the largest difference is the table's
entry. The difference is the Jacobi exchange (each link without delay one base step late) and,
where the tick is not a whole number of nanoseconds (the robot's 1/60 s), the timing on
libcosim's clock (docs/ssp.md)."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
from test_ssp_export import _libcosim
from test_ssp_importers import _shipped_ideal_scenarios

from pyco import scenario
from pyco.export.ssp import export_ssp
from pyco.paths import scenario_path

DOC = Path(__file__).resolve().parent.parent / "docs" / "ssp.md"
DURATION = 3.0
BEGIN, END = "<!-- distances: tests/test_ssp_distances.py -->", "<!-- end distances -->"


def _row(name, tmp):
    scn = scenario.load(scenario_path(name), [f"run.end_time={DURATION}"])
    result = scenario.run(scn)
    t, z = np.asarray(result.time), np.asarray(result.signals["plant.z"])
    done = export_ssp(scn, tmp)
    h_ns = int(round(done.base_step * 1e9))
    steps = int(round(t[-1] * 1e9)) // h_ns + 1
    z_lc = _libcosim(done.path, steps, ["plant.z"])[:, 0]
    t_lc = np.arange(1, steps + 1) * h_ns / 1e9
    at = np.interp(t, np.concatenate([[0.0], t_lc]), np.concatenate([[z[0]], z_lc]))
    return f"| `{name}` | {done.base_step * 1e3:g} ms | {t[-1]:g} s | {np.max(np.abs(at - z)):.1e} m |"


def test_the_docs_table_of_distances_is_what_the_runs_give(tmp_path):
    rows = [_row(name, tmp_path) for name in _shipped_ideal_scenarios()]
    table = "\n".join(
        ["| scenario | base step | compared over | max abs(z libcosim - z pyco) |", "|---|---|---|---|", *rows]
    )
    print("\n" + table)
    text = DOC.read_text(encoding="utf-8")
    m = re.search(re.escape(BEGIN) + r"\n(.*?)\n" + re.escape(END), text, flags=re.S)
    assert m, f"docs/ssp.md has no {BEGIN} ... {END} block"
    assert m.group(1).strip() == table
