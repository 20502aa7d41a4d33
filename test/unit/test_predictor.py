"""Multi-step SDR classifier: NuPIC's softmax rule, kernel vs reference, learning, decoding."""
import numpy as np
import pytest

from htm_core.predictor import (MultiStepPredictor, PredictorConfig, _learn_kernel,
                                _learn_reference, _softmax_kernel, _softmax_reference)


def random_patterns(rng, count, num_inputs=2048, active=40):
    return [np.sort(rng.choice(num_inputs, active, replace=False)).astype(np.int32)
            for _ in range(count)]


def test_kernels_match_reference_on_random_data():
    rng = np.random.default_rng(0)
    w_fast = rng.normal(0, 0.3, (50, 3, 12)).astype(np.float32)   # [row, step, bucket]
    w_ref = w_fast.copy()
    scratch = np.zeros(12)
    for _ in range(200):
        rows = rng.choice(50, 7, replace=False).astype(np.int32)
        rows[0] = -1                                   # unmapped input: ignored
        nb = int(rng.integers(1, 13))
        s = int(rng.integers(3))
        out = np.zeros(12)
        _softmax_kernel(w_fast, s, rows, nb, out)
        np.testing.assert_allclose(out[:nb], _softmax_reference(w_ref, s, rows, nb),
                                   rtol=1e-12)
        target = int(rng.integers(nb))
        _learn_kernel(w_fast, s, rows, nb, target, 0.05, scratch)
        _learn_reference(w_ref, s, rows, nb, target, 0.05)
        np.testing.assert_allclose(w_fast, w_ref, atol=1e-6)


def test_one_update_follows_sdr_classifier_rule():
    cfg = PredictorConfig(steps=(0,), alpha=0.5, num_inputs=10)
    p = MultiStepPredictor(cfg)
    p.compute([1, 2], bucket_index=2, actual_value=7.0)
    # before the update all 3 buckets had p = 1/3: dW = alpha * (onehot - 1/3) on rows 1, 2
    w = p.weights(0)
    expect = 0.5 * (np.array([0, 0, 1.0]) - 1 / 3)
    np.testing.assert_allclose(w[1], expect, atol=1e-7)
    np.testing.assert_allclose(w[2], expect, atol=1e-7)
    assert not w[0].any() and not w[3].any()
    assert p.actual_values.tolist()[2] == 7.0


def test_delayed_learning_uses_pattern_k_steps_back():
    cfg = PredictorConfig(steps=(2,), alpha=1.0, num_inputs=10)
    p = MultiStepPredictor(cfg)
    p.compute([0], 0, 0.0)
    p.compute([1], 0, 0.0)
    p.compute([2], 1, 1.0)            # learns pattern [0] -> bucket 1 (two records back)
    w = p.weights(2)
    assert w[0, 1] > 0 and not w[1].any() and not w[2].any()


def test_actual_value_moving_average():
    p = MultiStepPredictor(PredictorConfig(steps=(1,), act_value_alpha=0.3, num_inputs=4))
    p.compute([0], 0, 1.0)
    p.compute([0], 0, 2.0)
    assert p.actual_values[0] == pytest.approx(0.7 * 1.0 + 0.3 * 2.0)


def test_reference_and_numba_predictors_agree():
    rng = np.random.default_rng(1)
    pats = random_patterns(rng, 30, num_inputs=500, active=15)
    cfg = PredictorConfig(steps=(1, 3), alpha=0.2, num_inputs=500)
    fast, ref = MultiStepPredictor(cfg), MultiStepPredictor(cfg, use_numba=False)
    for t in range(120):
        b = int(rng.integers(0, 9))
        rf = fast.compute(pats[t % 30], b, float(b))
        rr = ref.compute(pats[t % 30], b, float(b))
        np.testing.assert_allclose(rf.probabilities, rr.probabilities, atol=1e-5)
        assert np.array_equal(rf.bucket, rr.bucket)
        np.testing.assert_allclose(rf.value, rr.value)
        np.testing.assert_allclose(rf.expectation, rr.expectation, rtol=1e-6)


def test_learns_a_mapping_several_steps_ahead():
    rng = np.random.default_rng(2)
    n = 25
    pats = random_patterns(rng, n)
    labels = rng.integers(0, 12, n)
    cfg = PredictorConfig(steps=(1, 5), alpha=0.3, num_inputs=2048)
    p = MultiStepPredictor(cfg)
    for t in range(15 * n):
        p.compute(pats[t % n], int(labels[t % n]), float(labels[t % n]))
    for i in range(n):
        r = p.infer(pats[i])
        assert r.bucket[0] == labels[(i + 1) % n]
        assert r.bucket[1] == labels[(i + 5) % n]
        assert r.probabilities[0].sum() == pytest.approx(1.0)


def test_tracks_sine_one_and_ten_steps_ahead_from_sdr_sequence():
    """A sine sampled 50 times a period, each phase an SDR; 5 % of the amplitude range."""
    rng = np.random.default_rng(3)
    period = 50
    pats = random_patterns(rng, period, num_inputs=4096)
    values = np.sin(2 * np.pi * np.arange(period) / period)
    resolution = 2.0 / 100

    def bucket(v):
        return int(round((v + 1.0) / resolution))
    cfg = PredictorConfig(steps=(1, 10), alpha=0.1, num_inputs=4096)
    p = MultiStepPredictor(cfg)
    for t in range(20 * period):
        i = t % period
        p.compute(pats[i], bucket(values[i]), float(values[i]))
    err1, err10 = [], []
    for t in range(period):
        r = p.compute(pats[t], bucket(values[t]), float(values[t]))
        err1.append(abs(r.for_step(1) - values[(t + 1) % period]))
        err10.append(abs(r.for_step(10) - values[(t + 10) % period]))
    assert max(err1) < 0.05 * 2.0 and max(err10) < 0.05 * 2.0
    # expectation is close too once the distribution is sharp
    assert abs(r.expectation[0] - values[0]) < 0.1


def test_state_round_trip_is_bit_identical():
    rng = np.random.default_rng(4)
    pats = random_patterns(rng, 10, num_inputs=300, active=10)
    cfg = PredictorConfig(steps=(1, 2), alpha=0.1, num_inputs=300)
    a = MultiStepPredictor(cfg)
    for t in range(25):
        a.compute(pats[t % 10], t % 4, float(t % 4))
    b = MultiStepPredictor.from_state(cfg, a.get_state())
    for t in range(25, 40):
        ra = a.compute(pats[t % 10], t % 5, float(t % 5))
        rb = b.compute(pats[t % 10], t % 5, float(t % 5))
        assert np.array_equal(ra.probabilities, rb.probabilities)
    with pytest.raises(ValueError, match='row map'):
        MultiStepPredictor.from_state(PredictorConfig(steps=(1, 2), num_inputs=301),
                                      a.get_state())


@pytest.mark.parametrize('kw', [dict(steps=()), dict(steps=(1, 1)), dict(steps=(-1,)),
                                dict(alpha=0), dict(act_value_alpha=1.0), dict(num_inputs=0)])
def test_bad_config_raises(kw):
    with pytest.raises(ValueError):
        PredictorConfig(**kw)


def test_bad_compute_input_raises():
    p = MultiStepPredictor(PredictorConfig(num_inputs=10))
    with pytest.raises(ValueError, match='0 <= index < 10'):
        p.compute([10], 0, 0.0)
    with pytest.raises(ValueError, match='bucket index'):
        p.compute([1], None, 0.0)
    with pytest.raises(ValueError, match='finite actual value'):
        p.compute([1], 0, float('nan'))
    assert p.compute([1], learn=False).bucket.tolist() == [-1]     # nothing learned yet
