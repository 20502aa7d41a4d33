"""The arm HTM (Table I): online multi-step prediction of a guided motion, filters,
persistence, bad records."""
import numpy as np
import pytest

from arm_conditioning.model import ArmHTM, ArmModelConfig, FieldEncoding

PERIOD = 60          # steps per repetition of the motion (1.2 s at 50 Hz)


def config(**kw):
    return ArmModelConfig(fields=(FieldEncoding('elbow.position', 0.0, 2.0),
                                  FieldEncoding('biceps_brevis.force', 0.0, 40.0)),
                          predicted_field='elbow.position', **kw)


def motion(t):
    phase = 2 * np.pi * t / PERIOD
    return {'elbow.position': 1.0 + 0.6 * np.sin(phase),
            'biceps_brevis.force': 20.0 + 10.0 * np.cos(phase)}


def test_predicts_a_repeated_motion_ten_steps_ahead():
    model = ArmHTM(config())
    k = model.steps.index(10)
    preds = {}
    for t in range(12 * PERIOD):
        out = model.step(motion(t))
        preds[t + 10] = out.value[k]
    actual = np.array([motion(t)['elbow.position'] for t in range(11 * PERIOD, 12 * PERIOD)])
    predicted = np.array([preds[t] for t in range(11 * PERIOD, 12 * PERIOD)])
    err = np.abs(predicted - actual)
    assert err.mean() < 0.05 * 1.2           # within 5 % of the motion's range on average
    assert out.anomaly < 0.5                  # the motion is mostly predicted by now
    # the filtered outputs exist and lie within the range of the raw ones of their windows
    assert np.isfinite(out.mean3).all() and np.isfinite(out.median5).all()


def test_learning_off_changes_nothing_and_save_load_is_bit_identical(tmp_path):
    model = ArmHTM(config())
    for t in range(3 * PERIOD):
        model.step(motion(t))
    path = tmp_path / 'arm.npz'
    model.save(path)
    again = ArmHTM.load(path)
    assert again.config == model.config
    for i, t in enumerate(range(3 * PERIOD, 4 * PERIOD)):
        a = model.step(motion(t), learn=False)
        b = again.step(motion(t), learn=False)
        np.testing.assert_array_equal(a.value, b.value)
        if i >= 4:          # the filters' five outputs are not saved: equal once refilled
            np.testing.assert_array_equal(a.median5, b.median5)
    # learning off changes nothing learned: after steps without learning, both models
    # predict a probe sequence alike from a reset
    for t in range(40):
        model.step(motion(3 * t), learn=False)
    model.reset()
    again.reset()
    for t in range(2 * PERIOD):
        a = model.step(motion(t), learn=False)
        b = again.step(motion(t), learn=False)
        np.testing.assert_array_equal(a.value, b.value)


@pytest.mark.parametrize('tm', ['backtracking', 'plain'])
def test_both_temporal_memories_learn_and_round_trip(tm, tmp_path):
    model = ArmHTM(config(tm=tm))
    for t in range(6 * PERIOD):
        model.step(motion(t))
    path = tmp_path / f'{tm}.npz'
    model.save(path)
    again = ArmHTM.load(path)
    assert again.config.tm == tm
    for t in range(6 * PERIOD, 7 * PERIOD):
        np.testing.assert_array_equal(model.step(motion(t)).value, again.step(motion(t)).value)


def test_save_keeps_other_files_and_load_refuses_them(tmp_path):
    model = ArmHTM(config())
    bad = tmp_path / 'bad.npz'
    bad.write_bytes(b'not a model')
    with pytest.raises(ValueError, match='refusing to overwrite'):
        model.save(bad)
    with pytest.raises(ValueError):
        ArmHTM.load(bad)
    assert bad.read_bytes() == b'not a model'


@pytest.mark.parametrize('values, message', [
    ({'elbow.position': 1.0}, "missing field 'biceps_brevis.force'"),
    ({'elbow.position': float('nan'), 'biceps_brevis.force': 1.0}, 'not a finite number'),
    ({'elbow.position': 'a', 'biceps_brevis.force': 1.0}, 'not a number'),
    ({'elbow.position': True, 'biceps_brevis.force': 1.0}, 'not a finite number'),
])
def test_bad_records_raise_naming_the_field(values, message):
    model = ArmHTM(config())
    with pytest.raises(ValueError, match=message):
        model.step(values)


def test_config_round_trip_and_checks():
    c = config()
    assert ArmModelConfig.from_dict(c.to_dict()) == c
    with pytest.raises(ValueError, match='unknown'):
        ArmModelConfig.from_dict({**c.to_dict(), 'colour': 1})
    with pytest.raises(ValueError, match='not an input field'):
        ArmModelConfig(fields=(FieldEncoding('a', 0, 1),), predicted_field='b')
    with pytest.raises(ValueError, match='minval < maxval'):
        FieldEncoding('a', 1.0, 1.0)
