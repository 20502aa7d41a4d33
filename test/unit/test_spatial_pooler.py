"""Spatial Pooler: fast kernels against the plain dense reference, then each rule by name."""
import sys
from pathlib import Path

import numpy as np
import pytest

from htm_core.spatial_pooler import SpatialPooler, SpatialPoolerConfig

sys.path.insert(0, str(Path(__file__).resolve().parent))
from reference_sp import ReferenceSP  # noqa: E402


def small_config(**kw):
    base = dict(input_size=64, column_dimensions=(8, 6), potential_radius=6, potential_pct=0.7,
                num_active_columns_per_inh_area=4, stimulus_threshold=2, update_period=10,
                duty_cycle_period=40, min_pct_overlap_duty_cycles=0.2,
                min_pct_active_duty_cycles=0.3)
    base.update(kw)
    return SpatialPoolerConfig(**base)


def random_sdr(rng, n, w):
    return np.sort(rng.choice(n, w, replace=False)).astype(np.int32)


@pytest.mark.parametrize('kw', [
    dict(global_inhibition=True),
    dict(global_inhibition=True, boost_mode='none', potential_radius=-1),
    dict(global_inhibition=False),
    dict(global_inhibition=False, wrap_around=False),
    dict(global_inhibition=True, boost_mode='exponential', boost_strength=3.0),
    dict(global_inhibition=True, stimulus_threshold=6, syn_perm_inactive_dec=0.2,
         syn_perm_below_stimulus_inc=0.05),
    dict(global_inhibition=True, boost_mode='none', stimulus_threshold=0, nupic_exact=True,
         syn_perm_active_inc=0.003, syn_perm_inactive_dec=0.0005),
], ids=['global-linear', 'global-whole-pool', 'local-wrap', 'local-clip', 'global-exp',
        'fast-decay', 'nupic-exact'])
def test_matches_reference(kw):
    cfg = small_config(**kw)
    sp = SpatialPooler(cfg, seed=2)
    ref = ReferenceSP(sp)
    rng = np.random.default_rng(1)
    pats = [random_sdr(rng, 64, 8) for _ in range(5)]
    for t in range(120):
        x = pats[t % 5] if rng.random() < 0.7 else random_sdr(rng, 64, 8)
        if cfg.nupic_exact and t % 17 == 3:
            x = x[:1] if t % 2 else x[:0]       # too few overlaps: zero-overlap winners
        learn = bool(rng.random() < 0.85)
        assert np.array_equal(sp.compute(x, learn), ref.compute(x, learn)), t
        assert np.array_equal(sp.overlaps, ref.overlaps)
        assert sp.inhibition_radius == ref.radius
        assert np.allclose(sp.boost_factors, ref.bf, rtol=1e-12, atol=0)
    for c in range(cfg.num_columns):
        pot, perm = sp.permanences(c)
        assert np.array_equal(perm, ref.perm[c, pot])
    assert np.array_equal(sp.active_duty_cycles, ref.adc)
    assert np.array_equal(sp.overlap_duty_cycles, ref.odc)


@pytest.mark.parametrize('kw', [
    dict(potential_radius=20, wrap_around=True),      # spans wrap past the last column word
    dict(potential_radius=20, wrap_around=False),
    dict(potential_radius=-1, column_dimensions=(10, 20)),   # 200 columns: a partial word
], ids=['wrap', 'clip', 'partial-word'])
def test_bit_plane_overlap_and_selection_match_reference(kw):
    """Several 64-column words: the bit-sliced overlap (inference leaves it in the planes)
    and the radix selection on them against the dense reference, ties included."""
    base = dict(input_size=128, column_dimensions=(16, 16), potential_pct=0.6,
                num_active_columns_per_inh_area=12, stimulus_threshold=1, boost_mode='none')
    base.update(kw)
    cfg = SpatialPoolerConfig(**base)
    sp = SpatialPooler(cfg, seed=7)
    ref = ReferenceSP(sp)
    rng = np.random.default_rng(3)
    for t in range(60):
        x = random_sdr(rng, 128, int(rng.integers(0, 40)))
        learn = bool(t % 3 == 0)
        assert np.array_equal(sp.compute(x, learn), ref.compute(x, learn)), t
        assert np.array_equal(sp.overlaps, ref.overlaps), t


def test_potential_pool_and_initial_permanences():
    cfg = SpatialPoolerConfig(input_size=1024, column_dimensions=(64, 32), potential_radius=16,
                              potential_pct=0.8)
    sp = SpatialPooler(cfg, seed=3)
    for c in (0, 700, 2047):
        pot, perm = sp.permanences(c)
        center = int((c + 0.5) * 1024 / 2048)
        assert pot.size == int(33 * 0.8 + 0.5)
        dist = np.minimum((pot - center) % 1024, (center - pot) % 1024)
        assert dist.max() <= 16                          # wraps around the input's ends
    whole = SpatialPooler(small_config(input_size=200, potential_radius=-1,
                                       potential_pct=0.5), seed=1)
    pot, _ = whole.permanences(5)
    assert pot.size == 100 and pot.min() >= 0 and pot.max() < 200
    perms = np.concatenate([sp.permanences(c)[1] for c in range(2048)])
    connected = perms >= 0.2
    assert 0.45 < connected.mean() < 0.55                  # NuPIC: half of the pool connected
    assert perms.max() <= 1.0 and np.all((perms == 0) | (perms >= 0.025))   # trimmed
    assert np.all(sp.connected_counts() >= cfg.stimulus_threshold)


def test_exactly_the_target_number_of_active_columns():
    cfg = SpatialPoolerConfig(input_size=256, column_dimensions=(32, 16), potential_radius=-1,
                              num_active_columns_per_inh_area=10)
    sp = SpatialPooler(cfg, seed=4)
    rng = np.random.default_rng(0)
    for t in range(60):
        out = sp.compute(random_sdr(rng, 256, 13), learn=t % 2 == 0)
        assert out.size == 10 and out.dtype == np.int32
        assert np.all(np.diff(out) > 0)


def test_stimulus_threshold_inhibits_weak_columns():
    cfg = small_config(stimulus_threshold=3)
    sp = SpatialPooler(cfg, seed=1)
    out = sp.compute(np.array([5], np.int32), learn=False)   # one bit: overlap <= 1 < 3
    assert out.size == 0
    assert np.all(sp.boosted_overlaps == 0)


def test_similar_inputs_give_overlapping_outputs():
    cfg = SpatialPoolerConfig(input_size=512, column_dimensions=(32, 32), potential_radius=-1,
                              num_active_columns_per_inh_area=20)
    sp = SpatialPooler(cfg, seed=5)
    rng = np.random.default_rng(2)
    moved = [0, 4, 8, 16, 32]
    overlap = np.zeros(len(moved))
    for _ in range(10):
        base = random_sdr(rng, 512, 32)
        out0 = sp.compute(base, learn=False)
        for j, m in enumerate(moved):
            keep = rng.choice(base, 32 - m, replace=False)
            new = rng.choice(np.setdiff1d(np.arange(512), base), m, replace=False)
            out = sp.compute(np.sort(np.concatenate([keep, new])).astype(np.int32), False)
            overlap[j] += np.intersect1d(out0, out).size / 20 / 10
    assert overlap[0] == pytest.approx(1.0)
    assert np.all(np.diff(overlap) < 0)                   # decreasing with input distance
    assert overlap[-1] < 0.3


def test_permanence_learning_eq5():
    cfg = small_config(potential_radius=-1, potential_pct=1.0, stimulus_threshold=0,
                       syn_perm_active_inc=0.04, syn_perm_inactive_dec=0.01)
    sp = SpatialPooler(cfg, seed=6)
    x = np.arange(0, 64, 4, dtype=np.int32)
    before = [sp.permanences(c)[1] for c in range(cfg.num_columns)]
    active = sp.compute(x, learn=True)
    on = np.isin(np.arange(64), x)
    for c in range(cfg.num_columns):
        pot, perm = sp.permanences(c)
        if c in active:
            exp = before[c] + np.where(on[pot], np.float32(0.04), np.float32(-0.01))
            exp = np.clip(exp.astype(np.float32), 0, 1)
            exp[exp < np.float32(0.02)] = 0                # trim at syn_perm_active_inc / 2
            assert np.array_equal(perm, exp)
            assert np.any(perm != before[c])
        else:
            assert np.array_equal(perm, before[c])        # only active columns learn


def test_inhibition_radius_update_eq6():
    cfg = SpatialPoolerConfig(input_size=128, column_dimensions=(128,), potential_radius=8,
                              global_inhibition=False, num_active_columns_per_inh_area=4,
                              stimulus_threshold=1, update_period=5)
    sp = SpatialPooler(cfg, seed=7)
    rng = np.random.default_rng(3)
    for _ in range(5):
        sp.compute(random_sdr(rng, 128, 12), learn=True)
    spans = []
    for c in range(128):
        pot, perm = sp.permanences(c)
        conn = pot[perm >= 0.2 - 1e-6]
        spans.append(conn.max() - conn.min() + 1 if conn.size else 0)
    expected = int(max(1.0, (np.mean(spans) * 128 / 128 - 1) / 2) + 0.5)
    assert sp.inhibition_radius == expected
    assert expected > 1
    glob = SpatialPooler(small_config(global_inhibition=True), seed=1)
    assert glob.inhibition_radius == 8                    # global: the largest dimension


def _ever_active(cfg, steps=150):
    sp = SpatialPooler(cfg, seed=8)
    rng = np.random.default_rng(4)
    pats = [random_sdr(rng, 64, 10) for _ in range(3)]
    for t in range(steps):
        sp.compute(pats[t % 3], learn=True)
    return sp


@pytest.mark.parametrize('mode', [dict(boost_mode='linear', max_boost=10.0),
                                  dict(boost_mode='exponential', boost_strength=10.0)],
                         ids=['linear', 'exponential'])
def test_boosting_raises_duty_cycles_of_starved_columns(mode):
    common = dict(potential_radius=-1, min_pct_active_duty_cycles=0.9,
                  min_pct_overlap_duty_cycles=0.0, stimulus_threshold=1)
    plain = _ever_active(small_config(boost_mode='none', **common))
    boosted = _ever_active(small_config(**mode, **common))
    starved = plain.active_duty_cycles == 0
    assert starved.sum() >= 10                            # 3 patterns reach few columns
    assert boosted.active_duty_cycles[starved].mean() > 0
    assert np.count_nonzero(boosted.active_duty_cycles) > np.count_nonzero(
        plain.active_duty_cycles)
    assert np.all(plain.boost_factors == 1.0)


def test_linear_boost_follows_fig4():
    # NuPIC order: boost factors first, then (every update_period steps) the minimum duty
    # cycles; after step 3 the factors use the minimum set at step 2 and step 3's duty cycles
    sp = SpatialPooler(small_config(max_boost=3.0, update_period=2), seed=1)
    for t in range(3):
        sp.compute(np.arange(t, 64, 3, dtype=np.int32), learn=True)
    adc, min_adc, bf = sp.active_duty_cycles, sp.min_active_duty_cycles, sp.boost_factors
    low = (min_adc > 0) & (adc < min_adc)
    assert low.any() and (~low).any()
    assert np.allclose(bf[low], 3.0 - 2.0 * adc[low] / min_adc[low])
    assert np.all(bf[~low] == 1.0)


def test_bump_up_weak_columns():
    cfg = small_config(update_period=1, min_pct_overlap_duty_cycles=1.0, boost_mode='none',
                       syn_perm_below_stimulus_inc=0.01)
    sp = SpatialPooler(cfg, seed=3)
    sp.compute(np.arange(0, 8, dtype=np.int32), learn=True)   # sets the minimum duty cycles
    weak = np.flatnonzero(sp.overlap_duty_cycles < sp.min_overlap_duty_cycles)
    before = {c: sp.permanences(c)[1] for c in weak}
    x = np.arange(0, 8, dtype=np.int32)
    active = set(sp.compute(x, learn=True))
    weak_now = [c for c in weak if c not in active and sp.overlaps[c] == 0]
    assert weak_now
    for c in weak_now:
        p = before[c] + np.float32(0.01)
        p[p < np.float32(0.025)] = 0
        assert np.array_equal(sp.permanences(c)[1], np.clip(p, 0, 1))


def test_learn_false_changes_nothing_but_activity():
    sp = SpatialPooler(small_config(), seed=2)
    rng = np.random.default_rng(0)
    for _ in range(30):
        sp.compute(random_sdr(rng, 64, 8))
    before = sp.get_state()
    for _ in range(20):
        sp.compute(random_sdr(rng, 64, 8), learn=False)
    after = sp.get_state()
    for key in before:
        if key not in ('overlaps', 'boosted_overlaps', 'active_columns'):
            assert np.array_equal(before[key], after[key]), key


def test_deterministic_for_a_seed():
    rng = np.random.default_rng(5)
    xs = [random_sdr(rng, 64, 8) for _ in range(40)]
    runs = []
    for seed in (11, 11, 12):
        sp = SpatialPooler(small_config(), seed=seed)
        runs.append([sp.compute(x).tolist() for x in xs])
    assert runs[0] == runs[1]
    assert runs[0] != runs[2]


def test_state_round_trip_is_bit_identical():
    cfg = small_config(global_inhibition=False)
    sp = SpatialPooler(cfg, seed=9)
    rng = np.random.default_rng(6)
    for _ in range(25):
        sp.compute(random_sdr(rng, 64, 8))
    state = sp.get_state()
    assert all(isinstance(v, np.ndarray) and v.dtype != object for v in state.values())
    sp2 = SpatialPooler.from_state(cfg, state)
    for t in range(60):
        x = random_sdr(rng, 64, 8)
        assert np.array_equal(sp.compute(x, t % 3 != 0), sp2.compute(x, t % 3 != 0))
    a, b = sp.get_state(), sp2.get_state()
    assert all(np.array_equal(a[k], b[k]) for k in a)
    with pytest.raises(ValueError, match='shape'):
        SpatialPooler.from_state(small_config(column_dimensions=(4, 4)), state)


def test_bad_input_raises():
    sp = SpatialPooler(small_config(), seed=1)
    with pytest.raises(ValueError, match=r'\[0, 64\)'):
        sp.compute(np.array([3, 64]))
    with pytest.raises(ValueError, match=r'\[0, 64\)'):
        sp.compute(np.array([-1, 3]))
    with pytest.raises(ValueError, match='strictly increasing'):
        sp.compute(np.array([9, 3], np.int32))
    with pytest.raises(ValueError, match='strictly increasing'):
        sp.compute(np.array([3, 3]))
    with pytest.raises(ValueError, match='integer'):
        sp.compute(np.array([1.0, 2.5]))
    with pytest.raises(ValueError, match='length 64'):
        sp.compute(np.zeros(63, bool))
    with pytest.raises(ValueError, match='1-D'):
        sp.compute(np.zeros((2, 3), np.int32))
    dense = np.zeros(64, bool)
    dense[[1, 5, 9, 20]] = True
    assert np.array_equal(sp.compute(dense, False), sp.compute(np.array([1, 5, 9, 20]), False))


def test_bad_config_raises():
    with pytest.raises(ValueError, match='boost_mode'):
        small_config(boost_mode='cubic')
    with pytest.raises(ValueError, match='exactly one'):
        small_config(num_active_columns_per_inh_area=0, local_area_density=0.0)
    with pytest.raises(ValueError, match='potential_pct'):
        small_config(potential_pct=0.0)
    with pytest.raises(ValueError, match='trim'):
        small_config(syn_perm_active_inc=0.5, syn_perm_connected=0.2)
    with pytest.raises(ValueError, match='stimulus_threshold'):
        SpatialPooler(small_config(potential_radius=1, stimulus_threshold=5), seed=1)


def nab_sp_config(**kw):
    """The SP of NAB's numenta detector (454 input bits), nupic.core-exact."""
    base = dict(input_size=454, column_dimensions=(2048,), potential_radius=454,
                potential_pct=0.8, stimulus_threshold=0, syn_perm_active_inc=0.003,
                syn_perm_inactive_dec=0.0005, duty_cycle_period=1000, boost_mode='none',
                max_boost=1.0, nupic_exact=True)
    base.update(kw)
    return SpatialPoolerConfig(**base)


def test_nupic_exact_initialisation_and_ties_match_nupic_core():
    """nupic_exact draws the pools and permanences of nupic.core 0.4.10's SpatialPooler for
    the same seed.  Expected values: printed by nupic.core 0.4.10's SpatialPooler itself
    (built unmodified beside the project; numbers only): per column, the pool size, its
    first (input, permanence) pairs, the connected and zero counts; then the winners of
    an empty input (every overlap 0: the 40 highest indices) and of input bit 5."""
    sp = SpatialPooler(nab_sp_config(), seed=1956)
    expected = {
        0: [(0, 0.973550022), (1, 0.926240027), (2, 0.136179999), (3, 0.0426199995),
            (4, 0.0333999991), (5, 0.979510009)],
        777: [(1, 0.0490900017), (3, 0.126660004), (4, 0.384860009), (5, 0.139290005),
              (6, 0.115110002), (7, 0.753539979)],
        2047: [(0, 0.413439989), (1, 0.942579985), (2, 0.982819974), (3, 0.769330025),
               (4, 0.499350011), (5, 0.0684200004)],
    }
    counts = {0: (191, 0), 777: (174, 0), 2047: (179, 4)}
    for c, pairs in expected.items():
        pot, perm = sp.permanences(c)
        assert pot.size == 363
        assert pot[:6].tolist() == [i for i, _ in pairs]
        assert perm[:6].tolist() == [float(np.float32(p)) for _, p in pairs]
        assert (int(np.count_nonzero(perm >= np.float32(0.2))),
                int(np.count_nonzero(perm == 0))) == counts[c]
        assert sp.connected_counts()[c] == counts[c][0]
    assert sp.compute(np.zeros(0, np.int32)).tolist() == list(range(2008, 2048))
    assert sp.compute(np.array([5], np.int32)).tolist() == [
        1945, 1952, 1957, 1958, 1959, 1963, 1965, 1968, 1969, 1971, 1972, 1977, 1978, 1979,
        1980, 1985, 1991, 1993, 1994, 1996, 1998, 1999, 2000, 2001, 2005, 2007, 2008, 2013,
        2016, 2021, 2024, 2025, 2026, 2033, 2035, 2036, 2038, 2042, 2045, 2046]
    # the package's own draws differ, but keep the pool size rule
    own = SpatialPooler(nab_sp_config(nupic_exact=False), seed=1956)
    assert own.permanences(0)[0].size == 363
    assert not np.array_equal(own.permanences(0)[1], sp.permanences(0)[1])
