"""The onboard safeguards of [adaptive] and [observer], each against the failure it addresses.

References are computed here from the definitions (the paper's law, the first-order lag, the
jump rule), never copied from the code under test.
"""

import math

import numpy as np
import pytest
from conftest import fire

from pyco import scenario as sc
from pyco.components.adaptive import AdaptiveGain
from pyco.components.filters import JumpLimiter
from pyco.errors import ScenarioError

P, I, REF, K0 = 0.15, 0.02, 0.05, 20.0


def test_without_safeguards_the_law_is_the_papers_and_a_large_error_flips_the_gain():
    ag = AdaptiveGain("a", 1 / 15, gain0=K0, p=P, i=I, cov_ref=REF)
    cov = 10.0  # far beyond the set point: e = -9.95 < -1/P
    e = REF - cov
    gain, state, err = fire(ag, 0.0, cov=cov)
    assert (gain, state, err) == pytest.approx((K0 + P * K0 * e, K0, e), rel=1e-13)
    assert gain < 0  # the published law's used gain changes sign: the loop's feedback is positive


@pytest.mark.parametrize("cov", [1.0, 10.0, 1e3])
def test_used_gain_floor_keeps_the_loop_sign_whatever_the_covariance_error(cov):
    floor = 1.0
    ag = AdaptiveGain("a", 1 / 15, gain0=K0, p=P, i=I, cov_ref=REF, used_gain_min=floor)
    gain, state, _ = fire(ag, 0.0, cov=cov)
    assert gain == pytest.approx(max(K0 * (1 + P * (REF - cov)), floor), rel=1e-13) and gain >= floor
    assert state == K0  # the floor acts on the gain used, not on the state


def test_used_gain_floor_leaves_gains_above_it_untouched():
    ag = AdaptiveGain("a", 1 / 15, gain0=K0, p=P, i=I, cov_ref=REF, used_gain_min=1.0)
    assert fire(ag, 0.0, cov=0.3)[0] == pytest.approx(K0 * (1 + P * (REF - 0.3)), rel=1e-13)


def test_gain_state_floor_holds_under_a_lasting_huge_covariance():
    ag = AdaptiveGain("a", 1 / 15, gain0=K0, p=P, i=I, cov_ref=REF, gain_min=1.0, used_gain_min=1.0)
    for k in range(200):  # unbounded, K' (1 + I e) with e = -99.95 would be negative after one step
        gain, state, _ = fire(ag, k / 15, cov=100.0)
        assert state >= 1.0 and gain >= 1.0


def test_error_min_bounds_the_lowering_per_period_to_i_times_its_value():
    """The author's clip (error at most |cov_set_point| on the side that lowers the gain)."""
    ag = AdaptiveGain("a", 1 / 15, gain0=K0, p=P, i=I, cov_ref=REF, error_min=-REF)
    gain, _, err = fire(ag, 0.0, cov=50.0)
    assert err == -REF
    assert gain == pytest.approx(K0 * (1 - P * REF), rel=1e-13) and gain > 0  # 1 - P |cov_ref| > 0
    assert fire(ag, 1 / 15, cov=50.0)[1] == pytest.approx(K0 * (1 - I * REF), rel=1e-13)


def test_error_min_does_not_bound_the_raising_side():
    # which is why it lets the gain run away with a covariance that can be negative (the aligned one)
    ag = AdaptiveGain("a", 1 / 15, gain0=K0, p=0.0, i=I, cov_ref=REF, error_min=-REF)
    fire(ag, 0.0, cov=-5.0)
    assert fire(ag, 1 / 15, cov=0.0)[1] == pytest.approx(K0 * (1 + I * (REF + 5.0)), rel=1e-13)


def test_error_min_above_error_max_is_refused():
    with pytest.raises(ValueError, match="error_min"):
        AdaptiveGain("a", 1 / 15, gain0=K0, p=P, i=I, error_min=0.1, error_max=0.05)


def test_a_jump_beyond_the_limit_is_rejected_and_the_previous_value_held():
    j = JumpLimiter("j", 1 / 15, jump_max=0.2)
    assert fire(j, 0.0, x=0.10) == (0.10, 0.0)
    assert fire(j, 1 / 15, x=0.25) == (0.25, 0.0)  # a change of 0.15 <= 0.2 passes exactly
    assert fire(j, 2 / 15, x=3.0) == (0.25, 1.0)  # an outlier: held
    assert fire(j, 3 / 15, x=0.30) == (0.30, 0.0)  # back within 0.2 of the held value


def test_with_a_step_a_real_change_beyond_the_limit_is_followed_at_that_rate():
    jump_max, step, level = 0.25, 0.125, 1.0  # binary fractions: the sums are exact
    j = JumpLimiter("j", 1 / 15, jump_max=jump_max, jump_step=step)
    fire(j, 0.0, x=0.0)
    # the output climbs by `step` while the gap exceeds jump_max, then takes the value
    n_steps = round((level - jump_max) / step)  # 6: at 0.75 the gap is jump_max, accepted
    out = [fire(j, (k + 1) / 15, x=level) for k in range(n_steps + 1)]
    assert [o[0] for o in out[:n_steps]] == pytest.approx([step * (k + 1) for k in range(n_steps)])
    assert all(o[1] == 1.0 for o in out[:n_steps])
    assert out[n_steps] == (level, 0.0)


def test_jump_limiter_options_are_checked():
    with pytest.raises(ValueError, match="jump_step"):
        JumpLimiter("j", 0.1, jump_max=0.2, jump_step=0.2)
    with pytest.raises(ValueError, match="jump_max"):
        JumpLimiter("j", 0.1, jump_max=0.0)


def _write(tmp_path, text):
    p = tmp_path / "s.toml"
    p.write_text(text)
    return p


BASE = """
[run]
end_time = 3.0
seed = 4
[plant]
parameters = {{ z0 = 5.0 }}
[observer]
period = 0.05
noise_std = 0.5
{observer}
[controller]
gain = 1.0
"""


def test_scenario_jump_rule_on_the_observer_output_before_the_filter(tmp_path):
    """In the wired system: rejection acts on the raw observer output, the low-pass on what passed."""
    tau, T, jump_max = 0.2, 0.05, 0.4
    r = sc.run(sc.load(_write(tmp_path, BASE.format(observer=f"jump_max = {jump_max}\nfilter_tau = {tau}"))))
    _, raw = r.at_samples("observer.theta_z", T)
    _, kept = r.at_samples("jump.y", T)
    _, rejected = r.at_samples("theta_rejected", T)
    _, filt = r.at_samples("filter.y", T)
    y, expect = None, []
    for x in raw:  # the rule, independently
        y = x if y is None or abs(x - y) <= jump_max else y
        expect.append(y)
    assert np.array_equal(kept, expect)
    assert 0 < rejected.sum() < len(raw)  # noise of 0.5 1/s: some samples jump by more than 0.4
    alpha = 1 - math.exp(-T / tau)
    f = [kept[0]]
    for x in kept[1:]:
        f.append(f[-1] + alpha * (x - f[-1]))
    np.testing.assert_allclose(filt, f, rtol=1e-12, atol=1e-15)


def test_scenario_refuses_a_jump_step_not_below_jump_max(tmp_path):
    with pytest.raises(ScenarioError, match="jump_step"):
        sc.load(_write(tmp_path, BASE.format(observer="jump_max = 0.2\njump_step = 0.3")))
