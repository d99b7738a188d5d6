"""``pyco stability`` gives the critical gain of the sampled AND delayed loop, beside ZOH-only and continuous.

Reference (derived here, not by the code under test): at hover without drag the linearized loop
is ``theta[k+1] = theta[k] - a theta[k-d]`` with ``a = K T / (m z)`` (``u`` acts ``d`` samples
late).  Its characteristic polynomial ``w^(d+1) - w^d + a`` has a root on the unit circle at
``w = exp(i phi)`` when ``a = exp(i d phi) (1 - exp(i phi))`` is real and positive:
``phi = pi / (2 d + 1)`` and ``a = 2 sin(pi / (2 (2 d + 1)))``, so
``K = 2 sin(pi / (4 d + 2)) m z / T`` -- for ``d = 0`` the paper's ``2 z / T`` (m = 1 kg).
"""

from __future__ import annotations

import json
import math

import pytest
from conftest import pyco_main

M = 1.0  # kg, the shipped VerticalQuadrotor's default mass (pyco info VerticalQuadrotor)


def test_the_sampled_and_delayed_critical_gain_matches_the_characteristic_polynomial(capsys):
    rc, out, err = pyco_main(
        "stability", "--z", "2,8", "--period", "0.03,0.05", "--delay", "0,0.15", "--theta-ref", "0", "--drag", "0",
        "--json", capsys=capsys,
    )  # fmt: skip
    assert rc == 0, err
    rows = json.loads(out)["sampled_delayed"]
    assert len(rows) == 8
    for r in rows:
        d = round(r["delay"] / r["period"])
        assert r["delay_samples"] == d
        expected = 2 * math.sin(math.pi / (4 * d + 2)) * M * r["z"] / r["period"]
        assert r["critical_gain_sampled_delayed"] == pytest.approx(expected, rel=1e-6), r
        assert r["critical_gain_zoh_only"] == pytest.approx(2 * M * r["z"] / r["period"], rel=1e-6)
        if d:  # the delay lowers the critical gain well below the ZOH-only one
            assert r["critical_gain_sampled_delayed"] < 0.5 * r["critical_gain_zoh_only"]


def test_a_delay_that_is_not_a_whole_number_of_periods_has_no_sampled_gain(capsys):
    rc, out, _ = pyco_main("stability", "--z", "1", "--period", "0.03", "--delay", "0.1", capsys=capsys)
    assert rc == 0
    assert "not a whole number of periods" in out
