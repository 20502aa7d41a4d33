"""Anomaly likelihood: NuPIC's rules (probation, fit, tail, filter, log scale) and behaviour
on realistic raw-score streams."""
import math

import numpy as np
import pytest

from htm_core.anomaly_likelihood import (AnomalyLikelihood, AnomalyLikelihoodConfig,
                                         log_likelihood, tail_probability)


def learned_stream(rng, n, p_error=0.03):
    """Raw scores of a learned periodic signal: mostly 0, rare small misses."""
    return np.where(rng.random(n) < p_error, rng.uniform(0.0, 0.1, n), 0.0)


def noisy_stream(rng, n):
    """A partly predictable stream: scores 0..0.3 on a fifth of the records."""
    return np.where(rng.random(n) < 0.2, rng.uniform(0.0, 0.3, n), 0.0)


def run(al, scores, values=None):
    if values is None:
        values = np.sin(np.arange(len(scores)) / 10.0)
    return np.array([al.compute(float(s), float(v)) for s, v in zip(scores, values)])


def reference_likelihoods(scores, values, cfg):
    """Plain lists, NuPIC's steps one by one (running-total moving averages)."""
    hist, out, dist, window, total, hl = [], [], None, [], 0.0, []
    for it, (s, v) in enumerate(zip(scores, values)):
        if it < cfg.learning_period + cfg.estimation_samples:
            out.append(0.5)
        else:
            if dist is None or it % cfg.reestimation_period == 0:
                h = hist[-cfg.historic_window_size:]
                skip = min(it, max(0, cfg.learning_period
                                   - max(0, it - cfg.historic_window_size)))
                w, t, avgs = [], 0.0, []
                for x, _ in h:
                    if len(w) == cfg.averaging_window:
                        t -= w.pop(0)
                    w.append(x)
                    t += x
                    avgs.append(t / len(w))
                if len(avgs) <= skip:
                    dist = (0.5, 1e3)
                else:
                    m = max(np.mean(avgs[skip:]), 0.03)
                    var = max(np.var(avgs[skip:]), 0.0003)
                    dist = (m, math.sqrt(var))
                    if np.var([y for _, y in h][skip:]) < 1.5e-5:
                        dist = (0.5, 1e3)
                hl = [tail_probability(a, *dist) for a in avgs[-cfg.averaging_window:]]
                window, total = w, t
            if len(window) == cfg.averaging_window:
                total -= window.pop(0)
            window.append(s)
            total += s
            q = tail_probability(total / len(window), *dist)
            f = 0.001 if (q <= 1e-5 and hl and hl[-1] <= 1e-5) else q
            hl = (hl + [q])[-cfg.averaging_window:]
            out.append(1.0 - f)
        hist.append((s, v))
    return np.array(out)


def test_matches_plain_reference_including_window_wrap():
    cfg = AnomalyLikelihoodConfig(learning_period=20, estimation_samples=30,
                                  historic_window_size=120, reestimation_period=17)
    rng = np.random.default_rng(0)
    scores = noisy_stream(rng, 600)
    scores[300:303] = 1.0
    scores[450:460] = 0.9
    values = rng.normal(size=600)
    got = run(AnomalyLikelihood(cfg), scores, values)
    np.testing.assert_allclose(got, reference_likelihoods(scores, values, cfg), atol=1e-9)


def test_probation_outputs_one_half():
    al = AnomalyLikelihood()
    scores = noisy_stream(np.random.default_rng(5), 389)
    out = run(al, scores)
    assert np.all(out[:388] == 0.5)               # learning_period 288 + estimation 100
    assert out[388] != 0.5 and al.distribution is not None


def test_low_on_learned_signal_high_on_spike():
    rng = np.random.default_rng(1)
    scores = learned_stream(rng, 3000)
    scores[2500:2505] = 1.0
    al = AnomalyLikelihood(AnomalyLikelihoodConfig(upper_tail_only=True))
    out = run(al, scores)
    assert out[400:2500].max() < 0.9
    assert out[2500:2506].max() > 0.9
    assert out[2500] > 0.99                      # first record of the burst


def test_nupic_two_sided_rule_on_normal_and_spike_streams():
    """NuPIC reflects low averages: a stream of exact zeros reads 0.958 (mean floor 0.03,
    sd floor sqrt(0.0003)); on NAB's log scale normal records stay below 0.5 and the spike
    exceeds it."""
    zeros = run(AnomalyLikelihood(), np.zeros(800))
    expect = 1.0 - 0.5 * math.erfc((0.03 / math.sqrt(0.0003)) / 1.4142)
    assert zeros[-1] == pytest.approx(expect, abs=1e-12)
    assert zeros[-1] == pytest.approx(0.958, abs=1e-3)
    rng = np.random.default_rng(2)
    scores = noisy_stream(rng, 3000)
    scores[2500:2505] = 1.0
    out = run(AnomalyLikelihood(), scores)
    logs = np.array([log_likelihood(x) for x in out])
    assert (logs[400:2500] >= 0.5).mean() < 0.005
    assert np.median(logs[400:2500]) < 0.1
    assert logs[2500:2506].max() > 0.8
    assert out[2500:2506].max() > 0.9


def test_filter_keeps_only_first_of_a_run_of_extreme_values():
    cfg = AnomalyLikelihoodConfig(learning_period=0, estimation_samples=200,
                                  reestimation_period=10000, averaging_window=1)
    al = AnomalyLikelihood(cfg)
    rng = np.random.default_rng(3)
    run(al, learned_stream(rng, 200))
    out = run(al, np.ones(4))
    assert out[0] > 0.99999
    assert out[1] == pytest.approx(0.999)      # tail <= 1e-5 right after another: 1e-3
    assert out[3] == pytest.approx(0.999)


def test_constant_metric_gives_null_distribution():
    al = AnomalyLikelihood(AnomalyLikelihoodConfig(learning_period=10, estimation_samples=20))
    run(al, np.full(40, 0.2), values=np.full(40, 3.0))
    assert al.distribution == (0.5, 1e6, 1e3)


def test_log_likelihood_formula():
    assert log_likelihood(0.5) == pytest.approx(math.log(0.5000000001) / math.log(1e-10))
    assert log_likelihood(0.99999) == pytest.approx(0.5, abs=1e-5)
    assert log_likelihood(1.0) == pytest.approx(1.0)


def test_state_round_trip_continues_identically():
    cfg = AnomalyLikelihoodConfig(learning_period=20, estimation_samples=30,
                                  historic_window_size=100, reestimation_period=13)
    rng = np.random.default_rng(4)
    scores = noisy_stream(rng, 400)
    a = AnomalyLikelihood(cfg)
    run(a, scores[:250])
    b = AnomalyLikelihood.from_state(cfg, a.get_state())
    assert np.array_equal(run(a, scores[250:]), run(b, scores[250:]))
    with pytest.raises(ValueError, match='expected shape'):
        AnomalyLikelihood.from_state(AnomalyLikelihoodConfig(), a.get_state())


@pytest.mark.parametrize('raw', [-0.1, 1.5, float('nan'), 'x', None])
def test_bad_scores_raise(raw):
    with pytest.raises(ValueError):
        AnomalyLikelihood().compute(raw)


@pytest.mark.parametrize('kw', [dict(learning_period=-1), dict(estimation_samples=0),
                                dict(historic_window_size=50, estimation_samples=100),
                                dict(averaging_window=0), dict(reestimation_period=1.5)])
def test_bad_config_raises(kw):
    with pytest.raises(ValueError):
        AnomalyLikelihoodConfig(**kw)


def test_peek_returns_the_next_likelihood_and_leaves_the_state_unchanged():
    """A trial likelihood (the Nav-HTM guard's) equals what compute gives next, through
    probation, the first fit and re-estimations; the stream afterwards is that of a twin
    that never peeked."""
    cfg = AnomalyLikelihoodConfig(learning_period=30, estimation_samples=20,
                                  historic_window_size=60, reestimation_period=7)
    rng = np.random.default_rng(4)
    scores = noisy_stream(rng, 300)
    scores[150] = 1.0
    a, b = AnomalyLikelihood(cfg), AnomalyLikelihood(cfg)
    for s in scores:
        trial = a.peek(float(s))
        assert a.peek(0.9) == a.peek(0.9)           # peeking twice changes nothing
        assert trial == a.compute(float(s)) == b.compute(float(s))
    assert a.get_state().keys() == b.get_state().keys()
    for key, value in a.get_state().items():
        np.testing.assert_array_equal(value, b.get_state()[key])
    with pytest.raises(ValueError):
        a.peek(1.5)
    assert a.iteration == b.iteration


def test_a_peek_then_compute_fits_once_per_due_record(monkeypatch):
    """The fit due at a record (first after probation, then every reestimation_period-th)
    runs once when the record is peeked and then computed, and a state saved between the
    two loads into a likelihood that continues identically."""
    cfg = AnomalyLikelihoodConfig(learning_period=30, estimation_samples=20,
                                  historic_window_size=60, reestimation_period=7)
    scores = noisy_stream(np.random.default_rng(5), 120)
    fits = []
    real = AnomalyLikelihood._estimate

    def counting(self):
        fits.append(self.iteration)
        real(self)

    monkeypatch.setattr(AnomalyLikelihood, '_estimate', counting)
    a, b = AnomalyLikelihood(cfg), AnomalyLikelihood(cfg)
    for i, s in enumerate(scores):
        a.peek(float(s))
        if i == 56:                             # due (56 = 8 x 7); peeked, not computed
            a = AnomalyLikelihood.from_state(cfg, a.get_state())
        assert a.compute(float(s)) == b.compute(float(s))
    first = cfg.probationary_period
    due = [first] + [i for i in range(first + 1, len(scores)) if i % 7 == 0]
    # b fits once per due record; a once too, plus the refit of the reloaded copy at 56
    assert sorted(fits) == sorted(due + due + [56])
