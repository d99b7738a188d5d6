"""Mutations of every shipped scenario: a run, a run that reports its error, or one-line errors -- never a
traceback, a hang or a crash.

The generator sets every key of the schema (present in the file or not) in every table of every shipped
scenario to hostile values (zero, negative, huge, non-finite, wrong types, huge strings, nested arrays),
validates each mutant, and runs a seeded sample of the valid ones for a short time.  A second set of
mutations is applied to the TOML text and run through the command line.
"""

from __future__ import annotations

import copy
import json
import random
import signal

import pytest

from pyco import scenario as sc
from pyco.cli import main
from pyco.errors import ScenarioError
from pyco.paths import scenario_dir
from pyco.scenario import schema

SHIPPED = sorted(scenario_dir().rglob("*.toml"))
HOSTILE = [
    0,
    -1,
    1,
    0.5,
    -1e-9,
    1e308,
    -1e308,
    2**62,
    float("inf"),
    True,
    "abc",
    "x" * 100_000,
    [1, [2, [3]]],
    {"a": 1},
    [160],
    [10**6, 10**6],
]
STOPS = {"end_time", "touchdown", "detector", "converged", "final_landing", "runaway", "error"}


def _mutants():
    for path in SHIPPED:
        raw = sc.read_toml(path)
        for table, cls in schema.TABLES.items():
            if table not in raw and table != "plant":
                continue
            for key in cls.specs():
                for value in HOSTILE:
                    m = copy.deepcopy(raw)
                    m.setdefault(table, {})[key] = value
                    yield path, f"{table}.{key}={str(value)[:20]}", m
        for name in ("m", "z0", "rho", "C_D", "A", "vz0", "gust_frequency", "nope"):
            for value in (0.0, -1.0, 1e308, 1e5):
                m = copy.deepcopy(raw)
                m.setdefault("plant", {}).setdefault("parameters", {})[name] = value
                yield path, f"plant.parameters.{name}={value}", m


def _check_error(exc: ScenarioError, path):
    lines = str(exc).splitlines()
    assert lines, "an empty error"
    for line in lines:
        assert line.startswith(str(path)), line
        assert "[" in line and len(line) < 2000, line


class _Hang(Exception):
    pass


def _alarm(signum, frame):
    raise _Hang()


def test_every_mutant_is_valid_or_a_clean_error():
    valid = []
    n = 0
    for path, label, raw in _mutants():
        n += 1
        try:
            scn = sc.from_dict(raw, path=path)
        except ScenarioError as exc:
            _check_error(exc, path)
            continue
        valid.append((path, label, scn))
    assert n > 5000 and len(valid) > 100, (n, len(valid))
    # run a seeded sample of the valid mutants, each for a short time
    rng = random.Random(0)
    old = signal.signal(signal.SIGALRM, _alarm)
    try:
        for path, label, scn in rng.sample(valid, 40):
            scn.tables["run"].end_time = min(scn.run.end_time, 1.0)
            signal.alarm(60)
            try:
                result = sc.run(scn)
            except ScenarioError as exc:  # found when the system is built (e.g. a period that is no tick)
                _check_error(exc, path)
                continue
            except _Hang:
                pytest.fail(f"{path.name} {label}: hung")
            finally:
                signal.alarm(0)
            s = result.summary()
            assert s["stop_reason"] in STOPS, (label, s["stop_reason"])
            json.dumps(s, allow_nan=False)
    finally:
        signal.signal(signal.SIGALRM, old)


BASE = SHIPPED[0].read_text() if SHIPPED else ""
TEXT_MUTATIONS = [
    ("end_time", "end_time = 1" + "0" * 10000),  # an integer of 10000 digits
    ("end_time", "end_time = " + "[" * 200 + "]" * 200),  # deeply nested arrays
    ("end_time", 'end_time = 1.0\nname = "' + "n" * 1_000_000 + '"'),  # a 1 MB string
    ("end_time", "end_time = 1e308"),
    ("end_time", "end_time = 9223372036854775808"),  # beyond TOML's integers
    ("end_time", "end_time = nan"),
]


@pytest.mark.parametrize("key, replacement", TEXT_MUTATIONS, ids=["digits", "nesting", "1MB", "1e308", "2**63", "nan"])
def test_text_mutations_give_one_line_errors_and_exit_2(tmp_path, capsys, key, replacement):
    import re

    text = re.sub(rf"^{key} = .*$", replacement, BASE, count=1, flags=re.M)
    assert text != BASE
    p = tmp_path / "m.toml"
    p.write_text(text)
    signal.signal(signal.SIGALRM, _alarm)
    signal.alarm(20)
    try:
        rc = main(["run", str(p), "--out", str(tmp_path / "o")])
    finally:
        signal.alarm(0)
    err = capsys.readouterr().err
    assert rc == 2, err
    lines = err.strip().splitlines()
    assert lines and all(line.startswith("pyco: error: ") and len(line) < 600 for line in lines), err[:2000]
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize(
    "override, expected",
    [
        ("covariance.window=1", r"--set covariance.window: got 1, expected an integer >= 2"),
        ("plant.parameters.m=0", r"parameters.m: got 0, expected"),
        ("plant.parameters.z0=0", r"parameters.z0: got 0, expected >= 0.001 m"),
        ("controller.thrust_min=20", r"thrust_min: got 20.0 >= thrust_max"),
        ("covariance.pairing_offset=-1", r"pairing_offset: got -1, expected an integer >= 0"),
        ("controller.gain=1e308", r"--set controller.gain: got 1e\+308"),
        ("adaptive.cov_ref=1e308", r"--set adaptive.cov_ref: got 1e\+308"),
        ("estimators.gain_a=1e308", r"--set estimators.gain_a: got 1e\+308"),
        ("covariance.window=9223372036854775807", r"--set covariance.window: got 9223372036854775807"),
    ],
)
def test_the_reported_mutations_are_one_line_errors(tmp_path, capsys, override, expected):
    import re

    path = scenario_dir() / "edge_landing.toml"
    extra = ["--set", "controller.thrust_max=10"] if "thrust_min" in override else []
    rc = main(["run", str(path), "--set", override, *extra, "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert rc == 2, err
    assert re.search(expected, err), err
    assert not (tmp_path / "o").exists()
