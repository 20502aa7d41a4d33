"""Baselines beside the HTM: persistence and an online AR model fitted by RLS."""
import numpy as np
import pytest

from arm_conditioning.baselines import OnlineARPredictor, PersistencePredictor


def test_persistence_predicts_the_value_now():
    p = PersistencePredictor(steps=(1, 5))
    assert p.update(2.5).tolist() == [2.5, 2.5]


def test_ar_learns_a_sine_ten_steps_ahead_from_the_past_only():
    # a pure sine satisfies x(t+k) = a x(t) + b x(t-1): an AR(2) model predicts it exactly
    t = np.arange(3000)
    x = np.sin(2 * np.pi * t / 80)
    ar = OnlineARPredictor(steps=(1, 10), order=2, lam=1.0)
    preds = np.array([ar.update(v) for v in x])
    err10 = np.abs(preds[2000:-10, 1] - x[2010:])
    assert err10.max() < 1e-3
    # the prediction made at t uses nothing after t: the last output is for x[-1] + 10
    assert preds.shape == (3000, 2)


def test_ar_predicts_persistence_until_it_has_its_lags_and_rejects_nan():
    ar = OnlineARPredictor(steps=(3,), order=4)
    assert ar.update(1.0).tolist() == [1.0]
    with pytest.raises(ValueError, match='finite'):
        ar.update(float('nan'))
    ar.reset()
    assert ar.update(7.0).tolist() == [7.0]


@pytest.mark.parametrize('kw', [dict(steps=()), dict(steps=(0,)), dict(order=0), dict(lam=0)])
def test_bad_arguments(kw):
    with pytest.raises(ValueError):
        OnlineARPredictor(**kw)
