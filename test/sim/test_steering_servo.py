"""The steering servo model: stated bandwidth, rate limit and range (Assumption 2 under test)."""

import numpy as np
import pytest


def _hold_still(plant):
    """Drives braked, arm holding: only the steering moves."""
    plant.safe_stop()


def _gain_at(plant, frequency: float, amplitude: float = 0.02, periods: int = 8) -> float:
    """Amplitude ratio of the measured steering angle (wheel fl) to a sine set point."""
    _hold_still(plant)
    dt = plant.control_period
    n_settle = int(round(3 / frequency / dt))
    n = int(round(periods / frequency / dt))
    t = np.arange(n_settle + n) * dt
    omega = 2.0 * np.pi * frequency
    measured = np.empty(t.size)
    for k, tk in enumerate(t):
        angle = amplitude * np.sin(omega * tk)
        plant.set_steering(np.full(4, angle))
        plant.step()
        measured[k] = plant.state().steering_angles[0]
    tt, y = t[n_settle:] + dt, measured[n_settle:]
    basis = np.column_stack([np.sin(omega * tt), np.cos(omega * tt), np.ones_like(tt)])
    coef, *_ = np.linalg.lstsq(basis, y, rcond=None)
    return float(np.hypot(coef[0], coef[1]) / amplitude)


def test_steering_meets_its_stated_bandwidth(plant):
    f_bw = plant.steering_bandwidth
    gain_bw = _gain_at(plant, f_bw)
    # −3 dB (0.708) at the stated bandwidth, within ±1 dB, on the ground (scrub load).
    assert 10 ** (-4 / 20) < gain_bw < 10 ** (-2 / 20), gain_bw
    assert _gain_at(plant, f_bw / 5, periods=4) > 0.95
    assert _gain_at(plant, 3 * f_bw) < 0.3


def test_steering_rate_limit_and_settling(plant):
    _hold_still(plant)
    limit = plant.steering_rate_limit
    target = 1.2
    plant.set_steering(np.full(4, target))
    angles, reference_rates = [], []
    for _ in range(1500):
        plant.step()
        s = plant.state()
        angles.append(s.steering_angles.copy())
        reference_rates.append(plant.steering_reference_rate.copy())
    angles = np.asarray(angles)
    # The servo's reference never exceeds the limit; the wheels follow it: their
    # mean rate over 20 ms windows (the instantaneous rate jitters with the
    # tyre scrub, and more so on the front wheels, which carry the arm) stays
    # within 10 % of the limit.
    assert np.max(np.abs(reference_rates)) <= limit + 1e-12
    window = 20
    mean_rates = (angles[window:] - angles[:-window]) / (window * plant.control_period)
    assert np.max(np.abs(mean_rates)) < 1.10 * limit
    assert np.max(np.abs(mean_rates)) > 0.95 * limit  # and the limit is reached
    # Rate-limited: after 0.4 s the wheels cannot be further than limit·0.4 s.
    assert np.all(angles[399] < limit * 0.4 + 0.01)
    np.testing.assert_allclose(angles[-1], target, atol=0.01)


def test_steering_range_is_enforced(plant):
    _hold_still(plant)
    lo, hi = plant.description.geometry.steering_range
    plant.set_steering(np.array([10.0, -10.0, hi + 0.5, lo - 0.5]))
    plant.step(3000)
    angles = plant.state().steering_angles
    np.testing.assert_allclose(angles, [hi, lo, hi, lo], atol=0.02)
    assert np.all(angles <= hi + 0.02) and np.all(angles >= lo - 0.02)


@pytest.mark.parametrize('ff', [False, True])
def test_rate_feed_forward_reduces_ramp_lag(plant, ff):
    _hold_still(plant)
    rate = 0.5
    dt = plant.control_period
    for k in range(1000):
        angle = rate * (k + 1) * dt
        plant.set_steering(np.full(4, angle), np.full(4, rate) if ff else None)
        plant.step()
    lag = angle - plant.state().steering_angles[0]
    # Second-order model: ramp lag 2ζ/ω_n · rate without feed-forward, ~0 with it.
    model_lag = 2 * plant.config.steering_damping_ratio / (
        2 * np.pi * plant.steering_bandwidth) * rate
    if ff:
        assert abs(lag) < 0.25 * model_lag
    else:
        assert lag == pytest.approx(model_lag, rel=0.3)
