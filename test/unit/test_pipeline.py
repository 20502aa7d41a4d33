"""HTMModel: encoder -> SP -> TM -> predictor -> likelihood, parameter sets, save/load."""
import dataclasses
import hashlib

import numpy as np
import pytest

from htm_core import params
from htm_core.anomaly_likelihood import AnomalyLikelihoodConfig
from htm_core.persistence import save_state
from htm_core.pipeline import HTMModel, HTMModelConfig
from htm_core.predictor import PredictorConfig
from htm_core.spatial_pooler import SpatialPoolerConfig
from htm_core.temporal_memory import TemporalMemoryConfig

PERIOD = 40
N_BITS = 400


def sine_config(steps=(1, 10), likelihood=None):
    enc = {'type': 'MultiEncoder', 'width': N_BITS, 'fields': [
        ['value', {'type': 'ScalarEncoder', 'w': 21, 'minval': -1.0, 'maxval': 1.0,
                   'n': N_BITS, 'radius': 0.0, 'resolution': 0.0, 'periodic': False,
                   'clip_input': True, 'name': 'value'}]]}
    sp = SpatialPoolerConfig(input_size=N_BITS, column_dimensions=(1024,),
                             potential_radius=N_BITS, potential_pct=0.8, global_inhibition=True,
                             num_active_columns_per_inh_area=20, stimulus_threshold=0,
                             syn_perm_connected=0.2, syn_perm_active_inc=0.02,
                             syn_perm_inactive_dec=0.005, syn_perm_below_stimulus_inc=0.02,
                             boost_mode='exponential', boost_strength=0.0)
    tm = TemporalMemoryConfig(column_count=1024, cells_per_column=8, activation_threshold=8,
                              min_threshold=6, initial_permanence=0.21,
                              connected_permanence=0.5, permanence_increment=0.1,
                              permanence_decrement=0.1, max_new_synapse_count=12,
                              max_segments_per_cell=32, max_synapses_per_segment=32)
    return HTMModelConfig(encoder=enc, sp=sp, tm=tm,
                          predictor=PredictorConfig(steps=steps, alpha=0.1,
                                                    num_inputs=1024 * 8),
                          predicted_field='value', likelihood=likelihood, sp_seed=1, tm_seed=2)


def sine(t):
    return float(np.sin(2 * np.pi * t / PERIOD))


@pytest.fixture(scope='module')
def trained():
    like = AnomalyLikelihoodConfig(learning_period=100, estimation_samples=100,
                                   reestimation_period=50)        # NuPIC two-sided rule
    model = HTMModel(sine_config(likelihood=like))
    results = [model.compute({'value': sine(t)}) for t in range(30 * PERIOD)]
    return model, results


def test_parameter_sets_build_valid_configs():
    for p in (params.nav_htm(), params.nav_htm(local_inhibition=True), params.arm_recall(),
              params.benchmark_stream(), params.benchmark_stream(potential_radius=16),
              params.nab_detector(0.0, 10.0, 4000), params.nab_detector(0, 10, 4000, 'tm_cpp')):
        sp, tm = p.sp_config(), p.tm_config()
        assert int(np.prod(sp.column_dimensions)) == tm.column_count
        if p.encoder is not None:
            cfg = p.model_config()
            assert p.build_encoder().width == cfg.sp.input_size
    nav = params.nav_htm()
    assert nav.sp_config().syn_perm_connected == 0.1
    assert nav.tm_config().connected_permanence == 0.2
    assert nav.tm_config().activation_threshold == 14
    nab = params.nab_detector(0.0, 130.0, 4000)
    assert nab.extras['resolution'] == pytest.approx(182.0 / 130)
    assert nab.likelihood.learning_period == 300 and nab.likelihood.estimation_samples == 300
    assert params.nab_probationary_period(10000) == 750


def test_tracks_sine_one_and_ten_steps_ahead(trained):
    model, _ = trained
    err1, err10 = [], []
    t0 = 30 * PERIOD
    for t in range(t0, t0 + 2 * PERIOD):
        r = model.compute({'value': sine(t)})
        err1.append(abs(r.predicted(1) - sine(t + 1)))
        err10.append(abs(r.predicted(10) - sine(t + 10)))
    amplitude_range = 2.0
    assert max(err1) < 0.05 * amplitude_range
    assert max(err10) < 0.05 * amplitude_range


def test_raw_anomaly_falls_and_likelihood_flags_a_spike(trained):
    model, results = trained
    raw = np.array([r.raw_anomaly for r in results])
    assert raw[:PERIOD].mean() > 0.5
    assert raw[-5 * PERIOD:].mean() < 0.1
    t0 = len(results) + 2 * PERIOD
    calm = [model.compute({'value': sine(t)}, learn=False) for t in range(t0, t0 + PERIOD)]
    assert max(r.likelihood for r in calm) < 0.9
    rng = np.random.default_rng(0)
    spike = [model.compute({'value': float(rng.uniform(-1, 1))}, learn=False)
             for _ in range(6)]
    assert max(r.likelihood for r in spike) > 0.9
    assert max(r.raw_anomaly for r in spike) > 0.5


def test_save_load_round_trip_is_bit_identical(tmp_path):
    like = AnomalyLikelihoodConfig(learning_period=20, estimation_samples=20,
                                   reestimation_period=7)
    a = HTMModel(sine_config(steps=(1, 3), likelihood=like))
    for t in range(120):
        a.compute({'value': sine(t)})
    path = tmp_path / 'model.npz'
    a.save(path)
    b = HTMModel.load(path, expect_config=a.config)
    for t in range(120, 200):
        ra = a.compute({'value': sine(t) + 0.05 * np.cos(t)})
        rb = b.compute({'value': sine(t) + 0.05 * np.cos(t)})
        assert np.array_equal(ra.active_columns, rb.active_columns)
        assert np.array_equal(ra.active_cells, rb.active_cells)
        assert ra.raw_anomaly == rb.raw_anomaly and ra.likelihood == rb.likelihood
        assert np.array_equal(ra.prediction.probabilities, rb.prediction.probabilities)
    a.save(path)                                            # same kind: overwrites
    c = HTMModel.load(path)
    sa, sc = a.get_state(), c.get_state()
    assert set(sa) == set(sc)
    for k in sa:
        assert np.array_equal(sa[k], sc[k], equal_nan=sa[k].dtype.kind == 'f'), k


def test_bad_files_are_refused_and_left_untouched(tmp_path):
    path = tmp_path / 'other.npz'
    save_state(path, 'SomethingElse', 1, {}, {'x': np.zeros(2)})
    before = hashlib.sha256(path.read_bytes()).hexdigest()
    with pytest.raises(ValueError, match="expected 'HTMModel'"):
        HTMModel.load(path)
    model = HTMModel(sine_config(steps=(1,)))
    with pytest.raises(ValueError, match='refusing to overwrite'):
        model.save(path)
    assert hashlib.sha256(path.read_bytes()).hexdigest() == before
    good = tmp_path / 'good.npz'
    model.save(good)
    other = sine_config(steps=(1, 2))
    with pytest.raises(ValueError, match='differs'):
        HTMModel.load(good, expect_config=other)
    newer = tmp_path / 'v2.npz'
    save_state(newer, 'HTMModel', 2, model.config.to_json(), model.get_state())
    with pytest.raises(ValueError, match='version 2'):
        HTMModel.load(newer)


def test_bad_records_raise():
    model = HTMModel(sine_config(steps=(1,)))
    with pytest.raises(ValueError, match="lacks field 'value'"):
        model.compute({'v': 0.0})
    with pytest.raises(ValueError, match='NaN'):
        model.compute({'value': float('nan')})
    with pytest.raises(ValueError, match='expected a mapping'):
        model.compute(0.5)
    with pytest.raises(ValueError, match=f'0 <= index < {N_BITS}'):
        model.compute(np.array([N_BITS + 3]))
    with pytest.raises(ValueError, match='encoder width'):
        HTMModel(HTMModelConfig(encoder=params.nav_htm_encoder_config(),
                                sp=sine_config().sp, tm=sine_config().tm))


def test_coarser_predictor_buckets_still_track_within_5_percent():
    cfg = dataclasses.replace(sine_config(steps=(1, 10)), predictor_bucket_width=6)
    model = HTMModel(cfg)
    for t in range(20 * PERIOD):
        r = model.compute({'value': sine(t)})
    assert model.predictor.num_buckets <= 380 // 6 + 1
    err = []
    for t in range(20 * PERIOD, 21 * PERIOD):
        r = model.compute({'value': sine(t)})
        err.append(max(abs(r.predicted(1) - sine(t + 1)), abs(r.predicted(10) - sine(t + 10))))
    assert max(err) < 0.05 * 2.0
    with pytest.raises(ValueError, match='predictor_bucket_width'):
        dataclasses.replace(cfg, predictor_bucket_width=0)


def test_file_whose_arrays_do_not_fit_its_config_is_refused(tmp_path):
    model = HTMModel(sine_config(steps=(1,)))
    for t in range(5):
        model.compute({'value': sine(t)})
    state = model.get_state()
    state['predictor.value/row_of'] = state['predictor.value/row_of'][:-1]
    path = tmp_path / 'bad.npz'
    save_state(path, 'HTMModel', 1, model.config.to_json(), state)
    with pytest.raises(ValueError, match='row map'):
        HTMModel.load(path)
    del state['predictor.value/row_of']
    save_state(path, 'HTMModel', 1, model.config.to_json(), state)
    with pytest.raises(ValueError, match='predictor state needs keys'):
        HTMModel.load(path)


def test_inconsistent_model_configs_raise():
    base = sine_config(steps=(1,))
    tm_small = dataclasses.replace(base.tm, column_count=512)
    with pytest.raises(ValueError, match='SP has 1024 columns but TM expects 512'):
        HTMModel(dataclasses.replace(base, tm=tm_small))
    with pytest.raises(ValueError, match='num_inputs'):
        HTMModel(dataclasses.replace(base, predictor=PredictorConfig(num_inputs=10)))
    with pytest.raises(ValueError, match="no field 'speed'"):
        HTMModel(dataclasses.replace(base, predicted_field='speed'))


def demo_record(t):
    """A 40-step corridor demonstration: slowing down, then turning left near an object."""
    t %= 40
    return {'category': t // 10, 'depth': 30.0 if t >= 30 else 120.0,
            'tran': 30.0 - 0.75 * t, 'rot': 0.0 if t < 20 else 1.5 * (t - 20)}


def test_nav_htm_predicts_both_speeds_and_round_trips(tmp_path):
    model = HTMModel(params.nav_htm().model_config())
    assert set(model.predictors) == {'tran', 'rot'}
    for t in range(8 * 40):
        model.compute(demo_record(t))
    err = []
    for t in range(8 * 40, 9 * 40):
        r = model.compute(demo_record(t))
        nxt = demo_record(t + 1)
        err.append(max(abs(r.predicted(1, 'tran') - nxt['tran']),
                       abs(r.predicted(1, 'rot') - nxt['rot'])))
    # Table 1's fast SP learning (+-0.05) keeps moving the columns, so a few records per
    # pass still miss; on average the error stays within 5 % of the [-50, 50] range
    assert np.mean(err) < 0.05 * 100.0
    assert np.median(err) < 2.0
    with pytest.raises(ValueError, match="'depth' is not predicted"):
        r.predicted(1, 'depth')
    path = tmp_path / 'nav.npz'
    model.save(path)
    again = HTMModel.load(path)
    for t in range(9 * 40, 9 * 40 + 10):
        a, b = model.compute(demo_record(t)), again.compute(demo_record(t))
        for f in ('tran', 'rot'):
            assert np.array_equal(a.predictions[f].probabilities, b.predictions[f].probabilities)


def test_parameter_sets_are_read_only_and_copy_on_change():
    nav = params.nav_htm()
    with pytest.raises(TypeError):
        nav.sp['potential_radius'] = 3
    wider = nav.with_changes(sp={'potential_radius': 32})
    assert wider.sp_config().potential_radius == 32
    assert nav.sp_config().potential_radius == 16
