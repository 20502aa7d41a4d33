"""The backtracking TM's synapse-freeing rules: 'fixed' (NuPIC's rule as meant) and
'nupic_core_0.4.10' (nupic.core 0.4.10's adaptSegment, the release behind NAB's shipped
numenta results), on hand-built segments whose expected results are worked out below."""
import numpy as np
import pytest

from htm_core import _bt_kernels as K
from htm_core.backtracking_tm import BacktrackingTM, BacktrackingTMConfig

CELL = 100                 # the segment's cell (column 12 with 8 cells per column)


def make_tm(rule, max_syn, **kw):
    cfg = dict(column_count=64, cells_per_column=8, activation_threshold=2, min_threshold=1,
               new_synapse_count=1, max_segments_per_cell=4, max_synapses_per_segment=max_syn,
               initial_permanence=0.21, connected_permanence=0.5, permanence_increment=0.1,
               permanence_decrement=0.1, pam_length=1, max_seq_length=0,
               synapse_free_rule=rule)
    cfg.update(kw)
    return BacktrackingTM(BacktrackingTMConfig(**cfg))


def apply_update(tm, synapses, update_cells):
    """A segment on CELL with ``synapses`` [(presynaptic cell, permanence)], then the
    update of it with ``update_cells`` (existing synapses among them are reinforced, the
    others are new); returns ({cell: permanence}, {ghost cells})."""
    tm._ctr[K.C_IT] = 1
    s = K._new_segment(CELL, 1, tm._ctr, tm._segi, tm._segdc, tm._seg_free, tm._cell_slots,
                       tm._cell_nslots)
    for src, p in synapses:
        K._add_synapse(s, src, np.float32(p), tm._fp[K.F_CONN], tm._M, tm._segi, tm._syn_src,
                       tm._syn_perm, tm._syn_loc, tm._blk_data, tm._blki, tm._prei, tm._bctr)
    tm._updi[0] = [CELL, s, 1, len(update_cells)]
    tm._upd_src[0, :len(update_cells)] = update_cells
    tm._ctr[K.C_NUPD] = 1
    K.adapt_segment(0, tm._ip, tm._fp, tm._ctr, tm._segi, tm._segdc, tm._syn_src, tm._syn_perm,
                    tm._syn_loc, tm._blk_data, tm._blki, tm._prei, tm._bctr, tm._seg_free,
                    tm._cell_slots, tm._cell_nslots, tm._updi, tm._upd_src, tm._mark, tm._tmp_f,
                    tm._tmp_i)
    tm.check_invariants()
    n = int(tm._segi[s, K.SG_N])
    nodes = s * tm._M + np.arange(n)
    syn = {int(tm._syn_src[i]): float(tm._syn_perm[i]) for i in nodes}
    ghosts = {int(tm._syn_src[i]) for i in nodes if tm._syn_loc[i] < 0}
    return syn, ghosts


def approx(d):
    return {k: pytest.approx(v, abs=1e-6) for k, v in d.items()}


def test_config_knows_the_rules():
    with pytest.raises(ValueError, match='synapse_free_rule'):
        BacktrackingTMConfig(synapse_free_rule='newest')
    assert BacktrackingTMConfig().synapse_free_rule == 'fixed'


# Segment (presynaptic cell: permanence), cap 6, update {11, 13, 20, 21}: the decrement
# removes 10 (0.05 - 0.1 <= 0), so 5 synapses + 2 new = 7 > 6 and one must be freed.
SEG_A = [(10, 0.05), (11, 0.30), (12, 0.15), (13, 0.60), (14, 0.40), (15, 0.25)]
UPD_A = [11, 13, 20, 21]


def test_fixed_rule_frees_the_weakest_synapse_outside_the_update():
    syn, ghosts = apply_update(make_tm('fixed', 6), SEG_A, UPD_A)
    # after -0.1 / +0.1: 11 .40, 12 .05, 13 .70, 14 .30, 15 .15 -> 12 (.05) is freed
    assert syn == approx({11: 0.40, 13: 0.70, 14: 0.30, 15: 0.15, 20: 0.21, 21: 0.21})
    assert not ghosts


def test_0410_rule_frees_by_the_positions_of_before_the_removal():
    syn, ghosts = apply_update(make_tm('nupic_core_0.4.10', 6), SEG_A, UPD_A)
    # positions outside the update before the removal: 0, 2, 4, 5.  Now position 0 holds
    # 11 (.40), 2 holds 13 (.70), 4 holds 15 (.15) and 5, past the end, still 15 (.15):
    # the weakest, position 4 (first of the tie), frees 15 -- 12 (.05) survives.
    assert syn == approx({11: 0.40, 12: 0.05, 13: 0.70, 14: 0.30, 20: 0.21, 21: 0.21})
    assert not ghosts


SEG_B = [(10, 0.60), (11, 0.40), (12, 0.30), (13, 0.05)]
UPD_B = [10, 20, 21]


def test_0410_rule_can_overfill_a_segment():
    fixed, _ = apply_update(make_tm('fixed', 4), SEG_B, UPD_B)
    assert fixed == approx({10: 0.70, 11: 0.30, 20: 0.21, 21: 0.21})        # 12 freed
    old, ghosts = apply_update(make_tm('nupic_core_0.4.10', 4), SEG_B, UPD_B)
    # the weakest "inactive" position is 3, past the new end (it still reads the removed 13
    # at -0.05): nothing is freed and both new synapses are added, 5 > 4
    assert old == approx({10: 0.70, 11: 0.30, 12: 0.20, 20: 0.21, 21: 0.21})
    assert not ghosts


SEG_C = [(10, 0.05), (11, 0.50), (12, 0.12)]
UPD_C = [11, 20]


def test_0410_rule_leaves_a_ghost_synapse_out_of_forward_propagation():
    fixed, _ = apply_update(make_tm('fixed', 2), SEG_C, UPD_C)
    assert fixed == approx({11: 0.60, 20: 0.21})                            # 12 freed
    tm = make_tm('nupic_core_0.4.10', 2)
    old, ghosts = apply_update(tm, SEG_C, UPD_C)
    # position 2 (past the end) still reads 12 (.02): "freeing" it removes nothing but
    # erases 12's forward link, so 12 stays on the segment as a ghost
    assert old == approx({11: 0.60, 12: 0.02, 20: 0.21})
    assert ghosts == {12}
    assert tm.num_ghost_synapses() == 1
    assert tm._prei[2, 12] == 0                    # cell 12 reaches no segment any more
    assert tm._prei[2, 11] == 1 and tm._prei[2, 20] == 1


def test_0410_rule_equals_the_fixed_one_without_removals():
    seg = [(10, 0.30), (11, 0.40), (12, 0.25), (13, 0.60)]
    a, _ = apply_update(make_tm('fixed', 4), seg, [13, 20])
    b, _ = apply_update(make_tm('nupic_core_0.4.10', 4), seg, [13, 20])
    assert a == b == approx({10: 0.20, 11: 0.30, 13: 0.70, 20: 0.21})       # 12 freed


def test_0410_rule_runs_a_jittered_sequence_consistently():
    tm = BacktrackingTM(BacktrackingTMConfig(
        column_count=256, cells_per_column=8, activation_threshold=6, min_threshold=4,
        new_synapse_count=12, max_segments_per_cell=32, max_synapses_per_segment=12,
        pam_length=3, max_seq_length=0, synapse_free_rule='nupic_core_0.4.10'), seed=8)
    rng = np.random.default_rng(8)
    perm = rng.permutation(256)
    seq = [np.sort(perm[i * 16:(i + 1) * 16]) for i in range(6)]
    for step in range(300):
        p = seq[step % 6].copy()
        if rng.random() < 0.3:
            p[:8] = rng.choice(np.setdiff1d(np.arange(256), p), 8, replace=False)
            p = np.sort(p)
        tm.compute(p)
        if step % 50 == 49:
            tm.check_invariants()
    assert tm.num_synapses() > 0 and tm.confident_columns.size > 0
