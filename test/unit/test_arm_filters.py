"""Eq. (1) and eq. (2) of the arm paper, on hand-worked values."""
import math

import numpy as np
import pytest

from arm_conditioning.filters import (MEDIAN_DELAY_STEPS, PredictionFilters, mean3_series,
                                      median5_series)


def test_mean_of_the_last_three_outputs_per_horizon():
    f = PredictionFilters(2)
    m, _ = f.update([1.0, 10.0])
    assert np.isnan(m).all()                     # eq. (1) needs three stored outputs
    f.update([2.0, 20.0])
    m, _ = f.update([6.0, 30.0])
    assert m.tolist() == [3.0, 20.0]             # (1 + 2 + 6) / 3, (10 + 20 + 30) / 3
    m, _ = f.update([7.0, 40.0])
    assert m.tolist() == [5.0, 30.0]             # (2 + 6 + 7) / 3, (20 + 30 + 40) / 3


def test_median_of_five_suppresses_a_spike_and_lags_two_steps():
    f = PredictionFilters(1)
    outs = [1.0, 2.0, 50.0, 4.0, 5.0, 6.0]       # a spike at t = 2
    meds = [f.update([p])[1][0] for p in outs]
    assert all(math.isnan(v) for v in meds[:4])
    # at t = 4 the window is outputs 0..4 = [1, 2, 50, 4, 5]: median 4, the filtered value of
    # the output made at t = 4 - 2 = 2, where the raw spike was
    assert meds[4] == 4.0
    assert meds[5] == 5.0                         # [2, 50, 4, 5, 6]
    assert MEDIAN_DELAY_STEPS == 2


def test_nan_in_a_window_gives_nan():
    f = PredictionFilters(1)
    for p in (1.0, float('nan'), 3.0):
        m, _ = f.update([p])
    assert math.isnan(m[0])
    for p in (4.0, 5.0, 6.0):
        m, med = f.update([p])
    assert m[0] == 5.0 and math.isnan(med[0])    # the NaN is still among the last five
    m, med = f.update([7.0])
    assert med[0] == 5.0                          # [3, 4, 5, 6, 7]


def test_series_forms_agree_with_the_stream():
    rng = np.random.default_rng(0)
    p = rng.normal(size=40)
    f = PredictionFilters(1)
    stream = np.array([f.update([v]) for v in p])[:, :, 0]     # (T, 2)
    np.testing.assert_array_equal(mean3_series(p), stream[:, 0])
    # the series median is aligned with the output it filters: known two steps later
    med = median5_series(p)
    np.testing.assert_array_equal(med[:-MEDIAN_DELAY_STEPS], stream[MEDIAN_DELAY_STEPS:, 1])
    assert np.isnan(med[-2:]).all() and np.isnan(med[:2]).all()


def test_reset_and_bad_shapes():
    f = PredictionFilters(3)
    for _ in range(5):
        f.update([1.0, 2.0, 3.0])
    f.reset()
    m, med = f.update([1.0, 2.0, 3.0])
    assert np.isnan(m).all() and np.isnan(med).all()
    with pytest.raises(ValueError, match='shape'):
        f.update([1.0, 2.0])
    with pytest.raises(ValueError):
        PredictionFilters(0)
