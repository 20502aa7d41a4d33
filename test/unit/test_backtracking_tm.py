"""Backtracking Temporal Memory (NuPIC's BacktrackingTM / Cells4 rules, own implementation)."""
import numpy as np
import pytest

from htm_core.backtracking_tm import BacktrackingTM, BacktrackingTMConfig

CPC = 8


def small_config(**kw):
    base = dict(column_count=256, cells_per_column=CPC, activation_threshold=8,
                min_threshold=6, new_synapse_count=12, max_segments_per_cell=32,
                max_synapses_per_segment=16, initial_permanence=0.21,
                connected_permanence=0.5, permanence_increment=0.1, permanence_decrement=0.1,
                pam_length=3, max_seq_length=0)
    base.update(kw)
    return BacktrackingTMConfig(**base)


def patterns(n, k=16, cols=256, seed=0):
    """n patterns of k columns each, pairwise disjoint."""
    rng = np.random.default_rng(seed)
    perm = rng.permutation(cols)
    assert n * k <= cols
    return [np.sort(perm[i * k:(i + 1) * k]) for i in range(n)]


def run_sequence(tm, seq, reps):
    for _ in range(reps):
        for p in seq:
            tm.compute(p)


def test_config_is_validated():
    with pytest.raises(ValueError, match='cells_per_column'):
        BacktrackingTMConfig(cells_per_column=1)
    with pytest.raises(ValueError, match='max_synapses_per_segment'):
        BacktrackingTMConfig(new_synapse_count=40, max_synapses_per_segment=32)
    with pytest.raises(ValueError, match='pam_length'):
        BacktrackingTMConfig(pam_length=0)
    with pytest.raises(ValueError, match='expected a BacktrackingTMConfig'):
        BacktrackingTM({})


def test_bad_columns_raise():
    tm = BacktrackingTM(small_config())
    with pytest.raises(ValueError, match='unique'):
        tm.compute([3, 3, 4])
    with pytest.raises(ValueError, match=r'\[0, 256\)'):
        tm.compute([300])


def test_first_input_bursts_and_nothing_is_learned_from_nothing():
    tm = BacktrackingTM(small_config())
    a = patterns(1)[0]
    tm.compute(a)
    expect = np.sort((a[:, None] * CPC + np.arange(CPC)).ravel())
    np.testing.assert_array_equal(tm.active_cells, expect)       # burst: no prediction
    assert tm.num_segments() == 0                                # no learning cells at t-1
    assert tm.confident_columns.size == 0


def test_sequence_is_learned_and_predicted():
    seq = patterns(6)
    tm = BacktrackingTM(small_config(), seed=3)
    run_sequence(tm, seq, 12)
    connected = []
    for i, p in enumerate(seq * 2):
        nxt = seq[(i + 1) % len(seq)]
        tm.compute(p)
        # the inference state is locked on: predicted cells only, no bursting column
        assert tm.active_cells.size < p.size * CPC // 2
        # every next column is confident (a segment with enough active synapses of any
        # permanence), every predicted column (connected synapses) is a confident one
        assert np.isin(nxt, tm.confident_columns).all()
        assert np.isin(tm.predicted_columns, tm.confident_columns).all()
        connected.append(np.isin(nxt, tm.predicted_columns).mean())
    # without resets the learning state learns the cycle as ever longer chains from start
    # cells (NuPIC's behaviour), so a few steps have a column predicted below connection
    assert np.mean(connected) > 0.9
    tm.check_invariants()


def test_one_learning_cell_per_active_column():
    rng = np.random.default_rng(5)
    seq = patterns(5, seed=1)
    tm = BacktrackingTM(small_config(max_seq_length=7), seed=1)
    for step in range(150):
        if rng.random() < 0.2:
            p = np.sort(rng.choice(256, 16, replace=False))
        else:
            p = seq[step % len(seq)]
        tm.compute(p)
        learn = tm.learn_cells
        np.testing.assert_array_equal(learn // CPC, p)            # exactly one per column
        pred = tm.learn_predicted_cells
        assert np.unique(pred // CPC).size == pred.size           # one predicted per column
    tm.check_invariants()


def test_new_segments_never_go_on_start_cells_and_synapse_to_learning_cells():
    seq = patterns(4, seed=2)
    tm = BacktrackingTM(small_config(), seed=2)
    prev_learn = None
    for p in seq * 3:
        before = {c: len(tm.segments_of_cell(c)) for c in range(256 * CPC)}
        tm.compute(p)
        for cell in range(256 * CPC):
            segs = tm.segments_of_cell(cell)
            if cell % CPC == 0:
                assert not segs, 'a start cell got a segment'
            if prev_learn is not None and len(segs) > before[cell]:
                # a segment created this step synapses onto the learning cells of t-1 only
                newest = segs[-1]
                src, perm = tm.segment_synapses(newest)
                if np.all(perm == np.float32(0.21)):
                    assert np.isin(src, prev_learn).all()
        prev_learn = tm.learn_cells


def test_pam_length_grace_then_start_cells():
    """Unpredictable input: the grace counter runs down from pamLength (NuPIC's setPamLength
    sets it so at the start), then the learning state starts over on the start cells (cell 0
    of each column), every pamLength steps."""
    for pam in (3, 5):
        tm = BacktrackingTM(small_config(pam_length=pam), seed=4)
        rng = np.random.default_rng(pam)
        starts = []
        for step in range(1, 4 * pam + 3):
            p = np.sort(rng.choice(256, 16, replace=False))
            tm.compute(p)
            if np.array_equal(tm.learn_cells, p * CPC):
                starts.append(step)
                assert tm.pam_counter == pam
            else:
                assert tm.pam_counter < pam
        assert starts == list(range(pam, 4 * pam + 3, pam))


def test_one_bad_input_does_not_restart_the_learning_state():
    seq = patterns(6, seed=3)
    noise = patterns(8, seed=3)[7]
    tm = BacktrackingTM(small_config(), seed=5)
    run_sequence(tm, seq, 10)
    for p in seq[:2]:
        tm.compute(p)
    assert tm.pam_counter == 3
    tm.compute(noise)                                 # out of sequence: grace period
    assert tm.pam_counter == 2
    assert not np.array_equal(tm.learn_cells, noise * CPC)


def test_max_seq_length_restarts_learning():
    seq = patterns(5, seed=6)
    tm = BacktrackingTM(small_config(max_seq_length=9), seed=6)
    lengths = []
    for _ in range(8):
        for p in seq:
            tm.compute(p)
            lengths.append(tm.learned_sequence_length)
    assert max(lengths) <= 9
    assert tm.learning_backtracks > 0               # restarts try a backtracked start first


def _best_learning_segment(tm, cell, learn):
    best, best_n = None, -1
    for s in tm.segments_of_cell(cell):
        src, _ = tm.segment_synapses(s)
        n = int(np.isin(src, learn).sum())
        if n > best_n:
            best, best_n = s, n
    return best


def test_queued_update_is_applied_only_when_the_column_turns_on():
    """The learning prediction's segment update is applied (+inc from the learning cells,
    -dec otherwise) when its column becomes active next, and dropped unapplied (no
    punishment) when it does not."""
    seq = patterns(4, seed=7)
    other = patterns(6, seed=7)[5]
    cfg = small_config()
    stream = seq * 8

    def feed(n):
        tm = BacktrackingTM(cfg, seed=7)
        for p in stream[:n]:
            tm.compute(p)
        return tm

    # the first step (after some training) whose learning state predicts the next input
    tm = BacktrackingTM(cfg, seed=7)
    for n, p in enumerate(stream, 1):
        tm.compute(p)
        pred = tm.learn_predicted_cells
        if n > 8 and pred.size and np.isin(pred // CPC, stream[n]).all():
            break
    else:
        pytest.fail('the learning state never predicted the next input')
    nxt = stream[n]
    learn_c = tm.learn_cells
    cell = int(pred[0])
    seg = _best_learning_segment(tm, cell, learn_c)
    src0, perm0 = tm.segment_synapses(seg)
    assert np.isin(src0, learn_c).sum() >= cfg.activation_threshold
    snapshot = {s: tm.segment_synapses(s) for c in nxt for i in range(CPC)
                for s in tm.segments_of_cell(c * CPC + i)}

    assert seg in snapshot
    # (a) the column stays off: nothing changes on the predicted columns' segments
    twin = feed(n)
    twin.compute(other)
    for s, (src, perm) in snapshot.items():
        s2, p2 = twin.segment_synapses(s)
        np.testing.assert_array_equal(s2, src)
        np.testing.assert_array_equal(p2, perm)

    # (b) the column turns on: the update is applied
    tm.compute(nxt)
    src1, perm1 = tm.segment_synapses(seg)
    from_learn = np.isin(src0, learn_c)
    kept = np.isin(src0, src1)
    old = dict(zip(src0.tolist(), perm0.tolist()))
    new = dict(zip(src1.tolist(), perm1.tolist()))
    for c in src0[from_learn]:
        assert new[c] == pytest.approx(min(1.0, old[c] + 0.1), abs=1e-6)
    for c in src0[~from_learn & kept]:
        assert new[c] == pytest.approx(old[c] - 0.1, abs=1e-6)
    assert not np.any(~from_learn & ~kept & (perm0 > 0.1 + 1e-6))   # only weak ones died
    grown = np.setdiff1d(src1, src0)
    assert np.isin(grown, learn_c).all()
    assert np.all(np.isclose([new[c] for c in grown], 0.21))
    assert src1.size <= cfg.max_synapses_per_segment


def test_segments_never_exceed_the_synapse_cap():
    tm = BacktrackingTM(small_config(max_synapses_per_segment=12, new_synapse_count=12,
                                     activation_threshold=6, min_threshold=4), seed=8)
    rng = np.random.default_rng(8)
    seq = patterns(6, seed=8)
    for step in range(200):
        p = seq[step % 6].copy()
        if rng.random() < 0.3:          # jitter half the columns so segments keep growing
            p[:8] = rng.choice(np.setdiff1d(np.arange(256), p), 8, replace=False)
            p = np.sort(p)
        tm.compute(p)
    for s in tm._live_segments():
        assert tm.segment_synapses(s)[0].size <= 12
    tm.check_invariants()


def test_same_seed_same_run_other_seed_other_run():
    seq = patterns(5, seed=9)

    def run(seed):
        tm = BacktrackingTM(small_config(), seed=seed)
        out = []
        for p in seq * 4:
            tm.compute(p)
            out.append((tm.confident_columns.tolist(), tm.learn_cells.tolist()))
        return out, tm.num_synapses()

    assert run(1) == run(1)
    assert run(1) != run(2)


def test_learning_off_changes_no_segment():
    seq = patterns(4, seed=10)
    tm = BacktrackingTM(small_config(), seed=10)
    run_sequence(tm, seq, 3)
    snap = {s: tm.segment_synapses(s) for s in tm._live_segments()}
    it = tm.iteration
    for p in seq:
        tm.compute(p, learn=False)
    assert tm.iteration == it
    assert set(snap) == set(tm._live_segments().tolist())
    for s, (src, perm) in snap.items():
        s2, p2 = tm.segment_synapses(s)
        np.testing.assert_array_equal(s2, src)
        np.testing.assert_array_equal(p2, perm)
