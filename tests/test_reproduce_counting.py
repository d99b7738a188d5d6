"""The report's counts, recomputed from results.json by rules written here: on the paper's own setups,
intercepts in metres (never dropped), variants apart; and every failed run of every sweep in the head."""

import csv
import json
import re

import pytest

from pyco.reproduce.compare import CLOSE, INTERCEPT_TOLERANCE, PAPER_SETUP, compare, compare_fit, variant
from pyco.reproduce.report import write_report

#: the tests of the session's quick reproduction run in one worker (it is made once per worker)
pytestmark = pytest.mark.xdist_group("quick_reproduction")

HEAD = re.compile(r"On the paper's own setups: (\d+) of (\d+) numbers agree")
FAILED = re.compile(r"Runs that did not detect, converge or land: (\d+)")


def own_count(results: dict) -> tuple[int, int]:
    """(agreeing, judged) of the rows on the paper's own setups: the paper's number as the reference
    (no other reference, no claimed direction), pyco run as the paper states it; a row with a tolerance
    in metres by its absolute difference, else by the relative one (CLOSE)."""
    good = n = 0
    for e in results["experiments"].values():
        for r in e["comparisons"]:
            if r.get("claim") or r.get("what") or r.get("setup") != PAPER_SETUP:
                continue
            o, p = r["ours"], r["paper"]
            if o is None or p is None:
                continue
            if r.get("tolerance") is not None:
                ok = abs(o - p) <= r["tolerance"]
            elif p != 0:
                ok = abs(o - p) / abs(p) <= CLOSE
            else:
                continue
            good, n = good + ok, n + 1
    return good, n


def _record(rows):
    return {
        "title": "t",
        "section": "s",
        "comparisons": rows,
        "findings": [],
        "failed": [],
        "settings": {},
        "seconds": 0,
    }


def synthetic_results() -> dict:
    """Two experiments: on the paper's setup a slope within 10 % (5 %), one outside (20 %), an intercept
    within 0.3 m (0.2 m off) and one outside (0.5 m off); a variant within, an analytic value, a direction."""
    clip = variant("error clip", "the author's onboard clip")
    a = compare_fit("fit", {"a": 0.063, "b": 0.0}, [0.06, -0.2])  # 5 %: agrees; 0.2 m: agrees
    a += compare_fit("fit", {"a": 0.06, "b": 0.0}, [0.06, -0.2], **clip)  # a variant: not on the paper's setup
    b = compare_fit("fit", {"a": 0.048, "b": 0.4}, [0.04, -0.1])  # 20 %: no; 0.5 m: no
    b.append(compare("law", 66.0, 66.7, what="analytic"))
    b.append(compare("PI spread", 0.02, 0.2, what="P controller", claim="smaller"))
    return {"quick": True, "experiments": {"one": _record(a), "two": _record(b)}}


def test_the_count_on_the_papers_setups_is_recomputed_from_a_synthetic_results_json(tmp_path):
    (tmp_path / "results.json").write_text(json.dumps(synthetic_results()))
    results = json.loads((tmp_path / "results.json").read_text())
    assert own_count(results) == (2, 4)  # by hand: the slope and intercept of "one", none of "two"
    write_report(tmp_path, results["experiments"], True, 1.0)
    report = (tmp_path / "report.md").read_text()
    assert HEAD.search(report).groups() == ("2", "4")
    # the summary by kind: variants, analytic values and directions apart
    assert "| variant | 2 | 2 |" in report and "| analytic | 1 | 1 |" in report and "| direction | 1 | 1 |" in report
    # the first table: the paper's number, its setup in pyco and the variant, by quantity
    line = next(x for x in report.splitlines() if x.startswith("| one | intercept b |"))
    assert "| -0.2 m |" in line and "0 m (+0.2, within 0.3 m: yes)" in line and "*error clip*: 0 m" in line
    two = next(x for x in report.splitlines() if x.startswith("| two | slope a |"))
    assert "0.048 s (+0.008, +20.0%)" in two


def test_an_intercept_is_counted_in_metres_and_a_variant_needs_its_reason():
    slope, intercept = compare_fit("f", {"a": 1.0, "b": 5.0}, [1.0, -0.2])
    assert intercept["tolerance"] == INTERCEPT_TOLERANCE and intercept["holds"] is False and slope["holds"]
    with pytest.raises(ValueError, match="reason"):
        compare("x", 1.0, 2.0, setup="another drag")
    with pytest.raises(ValueError, match="tolerance"):
        compare("x", 1.0, 2.0, "s", relative=False)


def test_the_count_of_a_quick_reproduction_is_recomputed_from_its_results_json(quick_reproduction):
    results, report = quick_reproduction["results"], quick_reproduction["report"]
    good, n = own_count(results)
    assert HEAD.search(report).groups() == (str(good), str(n))
    assert n >= 3  # the perfect landing's reading, the continuous onset and the fixed-gain onset at least
    for e in results["experiments"].values():  # every intercept against the paper is counted, in metres
        for r in e["comparisons"]:
            if "intercept" in r["quantity"] and r["paper"] is not None and not r["what"]:
                assert r["unit"] == "m" and r["tolerance"] == INTERCEPT_TOLERANCE, r["quantity"]
            if r["setup"] != PAPER_SETUP:
                assert r["reason"], r["quantity"]


def _goal(folder: str, row: dict) -> bool:
    if folder.startswith("detection_") or folder == "robot_fixed_gain_landing":
        return row["detection_height"] not in ("", None)
    if folder in ("robot_hover_paper_setup", "robot_outdoor_hover_paper_setup", "robot_zoom"):
        return row["stop_reason"] == "end_time"  # the paper's robot hovers have no stop: they fly to the end
    return row["stop_reason"] in ("converged", "final_landing", "touchdown")


def test_every_failed_run_of_every_sweep_is_in_the_heads_count(quick_reproduction):
    out, results = quick_reproduction["out"], quick_reproduction["results"]
    listed = {(f.get("sweep"), f.get("run_id")) for e in results["experiments"].values() for f in e["failed"]}
    missing, sweeps = [], 0
    for table in sorted(out.glob("*/runs/sweep.csv")):
        folder = table.parent.parent.name
        sweeps += 1
        with open(table, newline="") as fh:
            missing += [(folder, r["run_id"]) for r in csv.DictReader(fh) if not _goal(folder, r)]
    missing = [m for m in missing if m not in listed]
    assert sweeps >= 10 and missing == []
    total = sum(len(e["failed"]) for e in results["experiments"].values())
    assert FAILED.search(quick_reproduction["report"]).group(1) == str(total)


def test_records_of_an_older_layout_are_not_reused(tmp_path):
    """A folder reproduced before the rows had setups is redone, not mixed into the counts."""
    from pyco.reproduce import reproduce

    logs = []
    reproduce(tmp_path, quick=True, only=["perfect_landing_thrust"], log=logs.append)
    results = json.loads((tmp_path / "results.json").read_text())
    assert results["experiments"]["perfect_landing_thrust"]["comparisons"][0]["setup"] == PAPER_SETUP
    del results["record_format"]
    (tmp_path / "results.json").write_text(json.dumps(results))
    reproduce(tmp_path, quick=True, only=["perfect_landing_thrust"], log=logs.append)
    assert not any("reused" in line for line in logs)
