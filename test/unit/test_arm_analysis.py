"""The arm experiments' figures from arrays: alignment, repetitions, spikes, onsets, recall."""
import math

import numpy as np

from arm_conditioning import analysis as an


def test_at_target_lines_predictions_up_with_what_they_predict():
    made = np.array([10.0, 11.0, 12.0, 13.0])
    assert np.isnan(an.at_target(made, 2)[:2]).all()
    assert an.at_target(made, 2)[2:].tolist() == [10.0, 11.0]
    # eq. (2) made at t filters the k-step output made at t - 2: target t - 2 + k
    assert an.median_at_target(made, 3)[1:].tolist() == [10.0, 11.0, 12.0]


def test_repetitions_and_how_many_it_took():
    t = np.arange(500)
    x = np.sin(2 * np.pi * t / 50)
    starts = an.repetitions(x, 30)
    assert np.all(np.abs(np.diff(starts) - 50) <= 1) and len(starts) == 10
    perfect = an.repetition_errors(x.copy(), x, starts)
    assert all(r['within_10pct_share'] == 1.0 and r['mean_error_pct'] == 0.0 for r in perfect)
    # a prediction that is bad for the first three repetitions, then right
    pred = x.copy()
    pred[:starts[3]] += 0.5
    rows = an.repetition_errors(pred, x, starts)
    assert an.repetitions_until_within(rows, share=0.9) == 4
    assert an.repetitions_until_within(rows, mean_pct=10.0) == 4
    assert an.repetitions_until_within([{'within_10pct_share': 0.5}], share=0.9) is None


def test_spikes_are_jumps_the_motion_cannot_make():
    x = np.linspace(0, 1, 101)                 # steps of 0.01
    p = x.copy()
    p[50] += 0.2                               # one spike: up then down
    assert an.spikes(x, x) == 0 and an.spikes(p, x) == 2


def test_motion_onsets_and_stimulus_onsets():
    x = np.zeros(600)
    for start in (100, 400):
        x[start:start + 100] = np.sin(np.linspace(0, np.pi, 100))
    onsets = an.motion_onsets(x)
    assert np.all(np.abs(onsets - np.array([100, 400])) <= 1)
    knob = np.zeros(600)
    knob[90:110] = 1.0
    knob[395:405] = 0.2                        # below the threshold: no turn
    assert an.stimulus_onsets(knob).tolist() == [90]


def test_sine_dynamics_and_pattern_runs():
    period = 80
    t = np.arange(400)
    x = 0.02 + 0.015 * np.sin(2 * np.pi * t / period)
    sine = an.SineDynamics.fit(x, period)
    assert math.isclose(sine.offset, 0.02, abs_tol=1e-9)
    assert math.isclose(sine.amplitude, 0.015, rel_tol=1e-9)
    assert an.pattern_runs(x, sine) == [(1, 398)]
    # the recalled motion follows for 40 steps, sticks, then follows again from another phase
    y = np.concatenate([x[:40], np.full(30, x[39]), x[100:160]])
    runs = an.pattern_runs(y, sine)
    assert runs[0][0] == 1 and 35 <= runs[0][1] <= 40
    assert len(runs) == 2 and runs[1][1] >= 50
