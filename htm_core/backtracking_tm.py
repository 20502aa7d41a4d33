"""A backtracking Temporal Memory: the learning and inference rules of NuPIC's
``BacktrackingTM`` in its C++ form (nupic.core ``Cells4``), the TM behind Numenta's NAB
detector (``temporalImp: cpp``).  Facts read from numenta/nupic ``backtracking_tm.py`` /
``backtracking_tm_cpp.py`` and numenta/nupic.core ``Cells4.cpp``, ``Segment.cpp/.hpp``,
``Cell.cpp``; this is an independent implementation (kernels in :mod:`htm_core._bt_kernels`).

It keeps two cell states apart.

Learning state (one *learning cell* per active column at most)
    * Queued updates from the previous step are applied first: an update whose cell's
      column is active now is applied (positive reinforcement); every other update is
      dropped unapplied (no pooling), as is any update older than
      ``segment_update_valid_duration`` steps.  There is no separate punishment of a wrong
      prediction: synapses weaken only when their segment is reinforced without them.
    * The learning cell of an active column is the cell the learning state predicted at
      t-1, if any.  Otherwise it is the cell of the column's best segment with at least
      ``min_threshold`` synapses (any permanence) from the learning cells of t-1; that
      segment is reinforced at once and grows synapses to learning cells of t-1 up to
      ``new_synapse_count``.  Otherwise a random non-start cell (cells 1 .. n-1; cell 0 is
      the column's *start cell*) with fewer than ``max_segments_per_cell`` segments gets a
      new segment with ``new_synapse_count`` synapses to learning cells of t-1 (when every
      cell is full, the column's segment of lowest duty cycle is freed first).  When the
      whole model holds ``max_segments`` live segments (a limit of this package, not of
      Cells4), the same freeing comes first: in the column, or in the column holding the most
      segments if it holds none; so segment and synapse counts, memory and the cost of a
      step stay bounded however long the stream.
    * The input is "in sequence" when fewer than half (integer division) of its columns
      were unpredicted.  A grace counter is reset to ``pam_length`` on every input in
      sequence and counts down otherwise; when it reaches 0, or after
      ``max_seq_length`` learned steps, the learning state starts over: *learning
      backtracking* looks for the farthest of the last ``max_lrn_backtrack`` inputs from
      whose start cells a replay (read-only) stays in sequence up to the present, then
      replays from it learning; if none exists the learning cells become the start cells
      of the current input.  Queued updates are cleared.
    * The learning prediction for t+1: in each column the cell of the best segment with
      at least ``activation_threshold`` synapses (any permanence) from the learning cells;
      its update (its synapses from the learning cells, plus new synapses to them up to
      ``new_synapse_count``) is queued.
    * Best segment of a column: most active synapses, ties to the higher cell, then to the
      cell's earlier segment.  Reinforcement: +``permanence_increment`` to the segment's
      synapses from the update's cells, -``permanence_decrement`` to its other synapses
      (removed at permanence <= 0), new synapses at ``initial_permanence``; when they would
      exceed ``max_synapses_per_segment`` the weakest synapses outside the update are freed
      first (``synapse_free_rule='fixed'``, the default).
    * ``synapse_free_rule='nupic_core_0.4.10'``: the freeing of nupic.core 0.4.10 (with
      NuPIC 0.5.6 the release behind NAB's shipped numenta results; changed in nupic.core
      in 2017-02).  It differs only when an update both removes synapses by the decrement
      and has to free some: the synapses to free are then picked by their positions in the
      segment (presynaptic-cell order) of *before* the removals, reading what each position
      holds after the survivors closed up (positions past the new end still hold their old
      entries).  So the wrong synapses can be freed; a position past the end frees nothing
      (the segment then grows past ``max_synapses_per_segment``); and the presynaptic cell
      read there loses its forward link to the segment, which leaves its synapse, if it has
      one, as a *ghost*: on the segment (updates, learning-segment choice and the
      connected-synapse prediction test count it) but absent from forward propagation (the
      activity that selects segments for confidence and the learning prediction).

Inference state (``active_cells``, ``predicted_cells``, ``confident_columns``)
    * Active cells: in each active column its predicted cells, or all its cells (burst).
      A cell is predicted when a segment has >= ``activation_threshold`` active *connected*
      synapses (permanence >= ``connected_permanence``).
    * A column is *confident* (non-zero column confidence in NuPIC) when one of its
      segments has >= ``activation_threshold`` active synapses of any permanence.  NuPIC's
      TM region took the previous step's confident columns as the prediction the raw
      anomaly score compares the input with.
    * Inference backtracking: when fewer than half the input's columns were predicted, or
      fewer columns than half the running input density (0.99 / 0.01 average) are
      predicted next, the last ``max_inf_backtrack`` + 1 inputs are replayed from the
      start cells of the farthest first; the first start that stays in sequence gives the
      state and the history drops every input up to it; if none does, the burst state
      stays and the history is cleared.

Learning runs after inference in each step, so the confident columns of step t come from
the segments as they were before step t's learning.  Global decay and ``maxAge`` (0 in
the NAB set) are not implemented.

Random draws, made in Cells4's way: the new-segment cell is one uniform draw over the
eligible cells, the new synapses' cells one draw when a single cell is wanted, else selection
sampling in cell order, and an update's cells are kept sorted.  The generator is SplitMix64
by default; with ``nupic_exact`` it is nupic.core's (:mod:`htm_core.nupic_random`, seeded
with the TM seed), so the draws are Cells4's own.  With the 0.4.10 freeing rule this is
Cells4 step for step (checked row by row against nupic.core 0.4.10's Cells4 on NAB data; see
docs/htm_core_and_nab.md).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from htm_core import _bt_kernels as _k
from htm_core import _kernels as _kk
from htm_core._views import ColumnCells, Counter

__all__ = ['BacktrackingTMConfig', 'BacktrackingTM', 'FREE_RULES']

FREE_RULES = ('fixed', 'nupic_core_0.4.10')


@dataclass(frozen=True)
class BacktrackingTMConfig(ColumnCells):
    """Parameters (NuPIC's names in brackets; defaults are NuPIC's where NAB left them)."""

    column_count: int = 2048                # numberOfCols
    cells_per_column: int = 32              # cellsPerColumn
    activation_threshold: int = 13          # activationThreshold
    min_threshold: int = 10                 # minThreshold
    new_synapse_count: int = 20             # newSynapseCount
    max_segments_per_cell: int = 128        # maxSegmentsPerCell
    max_synapses_per_segment: int = 32      # maxSynapsesPerSegment
    # live segments of the whole model at most (not a Cells4 parameter; 0 = only the per-cell
    # limit, Cells4's own bound: 2048 x 31 x 128 = 8.1 million segments, several GB, which a
    # stream of noise fills only after some 300,000 rows, each dearer than the last).  When
    # the model holds this many, a new segment first frees the segment of lowest duty cycle
    # in its column (Cells4's rule for a full column), so the cost of a step and the memory
    # stay bounded on a stream of any length.  2**17 is above what any NAB file grows
    # (113,687 segments at most, art_noisy), so NAB's results are unchanged; memory at the
    # limit is about 100 MB, and the cost of a row grows with the limit.
    max_segments: int = 2 ** 17
    initial_permanence: float = 0.21        # initialPerm
    connected_permanence: float = 0.5       # connectedPerm
    permanence_max: float = 1.0             # permanenceMax
    permanence_increment: float = 0.1       # permanenceInc
    permanence_decrement: float = 0.1       # permanenceDec
    # segUpdateValidDuration: NuPIC forces 1 when doPooling is off, and this TM never pools
    segment_update_valid_duration: int = 1
    pam_length: int = 3                     # pamLength
    max_inf_backtrack: int = 10             # maxInfBacktrack
    max_lrn_backtrack: int = 5              # maxLrnBacktrack
    max_seq_length: int = 32                # maxSeqLength (0: no limit)
    # which synapses an update frees when a segment is full (see the module doc):
    # 'fixed' (NuPIC's rule as meant, nupic.core from 2017-02) or 'nupic_core_0.4.10' (the
    # nupic.core release behind NAB's shipped numenta results)
    synapse_free_rule: str = 'fixed'
    # draw from nupic.core's generator (htm_core.nupic_random, seeded with the TM seed)
    # instead of SplitMix64: Cells4's own draws
    nupic_exact: bool = False

    def __post_init__(self):
        def need(ok, what):
            if not ok:
                raise ValueError(f'BacktrackingTMConfig: {what}')
        need(self.column_count >= 1, 'column_count must be >= 1')
        need(self.cells_per_column >= 2, 'cells_per_column must be >= 2 (cell 0 is the '
             'start cell)')
        need(self.activation_threshold >= 1, 'activation_threshold must be >= 1')
        need(self.min_threshold >= 1, 'min_threshold must be >= 1')
        need(self.new_synapse_count >= 1, 'new_synapse_count must be >= 1')
        need(self.max_segments_per_cell >= 1, 'max_segments_per_cell must be >= 1')
        need(self.max_segments >= 0, 'max_segments must be >= 0 (0: no model-wide limit)')
        need(self.max_synapses_per_segment >= self.new_synapse_count,
             'max_synapses_per_segment must be >= new_synapse_count')
        need(0 < self.initial_permanence <= self.permanence_max, 'initial_permanence must be '
             'in (0, permanence_max]')
        need(0 < self.connected_permanence <= self.permanence_max, 'connected_permanence '
             'must be in (0, permanence_max]')
        need(self.permanence_increment >= 0 and self.permanence_decrement >= 0,
             'permanence increment / decrement must be >= 0')
        need(self.pam_length >= 1, 'pam_length must be >= 1')
        need(self.max_inf_backtrack >= 0 and self.max_lrn_backtrack >= 0,
             'backtrack lengths must be >= 0')
        need(self.max_seq_length >= 0, 'max_seq_length must be >= 0')
        need(self.segment_update_valid_duration >= 0,
             'segment_update_valid_duration must be >= 0')
        need(self.synapse_free_rule in FREE_RULES,
             f'synapse_free_rule must be one of {FREE_RULES}')


class BacktrackingTM:
    """The backtracking Temporal Memory (see module doc).

    Parameters
    ----------
    config : BacktrackingTMConfig
    seed : int
        Seed of the generator for new-segment cells and synapse sampling.
    """

    _SEG_INIT = 4096

    def __init__(self, config: BacktrackingTMConfig, seed: int = 42):
        if not isinstance(config, BacktrackingTMConfig):
            raise ValueError('expected a BacktrackingTMConfig')
        c = config
        self._cfg = c
        ncols, cpc, n = c.column_count, c.cells_per_column, c.cell_count
        old_rule = c.synapse_free_rule == 'nupic_core_0.4.10'
        # pool slots per segment: 0.4.10's rule can overfill a segment
        M = c.max_synapses_per_segment
        if old_rule:
            M += c.max_synapses_per_segment // 2 + 1
        self._M = M
        self._ip = np.zeros(_k.P_SIZE, np.int64)
        self._ip[[_k.P_COLS, _k.P_CPC, _k.P_ACT, _k.P_MIN, _k.P_NEW, _k.P_MAXSEG, _k.P_M,
                  _k.P_VALID, _k.P_PAM, _k.P_INFBT, _k.P_LRNBT, _k.P_MAXSEQ, _k.P_MAXSYN,
                  _k.P_FREE, _k.P_MAXTOT]] = [
            ncols, cpc, c.activation_threshold, c.min_threshold, c.new_synapse_count,
            c.max_segments_per_cell, M, c.segment_update_valid_duration, c.pam_length,
            c.max_inf_backtrack, c.max_lrn_backtrack, c.max_seq_length,
            c.max_synapses_per_segment, _k.FREE_0410 if old_rule else _k.FREE_FIXED,
            c.max_segments]
        self._fp = np.zeros(_k.F_SIZE, np.float32)
        self._fp[[_k.F_INIT, _k.F_CONN, _k.F_MAX, _k.F_DEC, _k.F_INC]] = [
            c.initial_permanence, c.connected_permanence, c.permanence_max,
            c.permanence_decrement, c.permanence_increment]
        self._ctr = np.zeros(_k.C_SIZE, np.int64)
        # NuPIC constructed Cells4 (counter pamLength + 1), then called setPamLength, which
        # sets the counter to pamLength: the first start-over is due after pamLength steps
        self._ctr[_k.C_PAM] = c.pam_length
        self._dens = np.zeros(1, np.float64)
        if c.nupic_exact:
            from htm_core.nupic_random import seeded_state
            self._rng = seeded_state(seed).astype(np.uint64)
        else:
            self._rng = np.array([np.random.SeedSequence(seed).generate_state(1, np.uint64)[0]],
                                 np.uint64)
        self._lrn = np.full((4, ncols), -1, np.int32)
        self._col_on = np.zeros(ncols, np.bool_)
        self._prei = np.zeros((3, n), np.int32)
        self._prei[:2] = -1
        self._bctr = np.zeros(_kk.C_SIZE, np.int64)
        self._blki = np.zeros((3, 0), np.int32)
        self._blk_data = np.zeros(0, np.int32)
        self._alloc_blocks(8192)
        self._cell_slots = np.full((n, c.max_segments_per_cell), -1, np.int32)
        self._cell_nslots = np.zeros(n, np.int32)
        ucap = ncols + 1
        self._updi = np.zeros((ucap, 4), np.int64)
        self._upd_src = np.zeros((ucap, max(M, c.new_synapse_count)), np.int32)
        self._mark = np.zeros(n, np.int64)
        self._tmp_f = np.zeros(M, np.float32)
        self._tmp_i = np.zeros(M, np.int32)
        self._col_seg = np.full(ncols, -1, np.int32)
        self._col_act = np.zeros(ncols, np.int32)
        self._cols_hit = np.zeros(ncols, np.int32)
        self._cells_buf = np.zeros(ncols, np.int32)
        self._cand_buf = np.zeros(max(ncols, cpc), np.int32)
        self._inf_act = np.zeros(n, np.int32)
        self._inf_pred = np.zeros(n, np.bool_)
        self._pred_list = np.zeros(n, np.int32)
        self._inf_pred1 = np.zeros(n, np.bool_)
        self._pred1_list = np.zeros(n, np.int32)
        self._conf = np.zeros(ncols, np.bool_)
        self._conf_list = np.zeros(ncols + 1, np.int32)
        self._bak_act = np.zeros(n, np.int32)
        self._bak_pred1 = np.zeros(n, np.bool_)
        self._bak_pred1_list = np.zeros(n, np.int32)
        self._inf_hist = np.zeros((c.max_inf_backtrack + 2, ncols), np.int32)
        self._inf_hist_n = np.zeros(c.max_inf_backtrack + 2, np.int32)
        self._lrn_hist = np.zeros((c.max_lrn_backtrack + 2, ncols), np.int32)
        self._lrn_hist_n = np.zeros(c.max_lrn_backtrack + 2, np.int32)
        self._segi = np.zeros((0, _k.SG_SIZE), np.int32)
        self._alloc(self._SEG_INIT if not c.max_segments else min(self._SEG_INIT, c.max_segments))
        self._anomaly = 0.0

    def _alloc(self, cap):
        """(Re)allocate the segment pool with capacity cap, keeping its contents."""
        M = self._M
        old = self._segi.shape[0]
        segi = np.zeros((cap, _k.SG_SIZE), np.int32)
        segi[:, _k.SG_CELL] = -1
        segdc = np.zeros(cap, np.float64)
        syn_src = np.zeros(cap * M, np.int32)
        syn_perm = np.zeros(cap * M, np.float32)
        syn_loc = np.zeros(cap * M, np.int32)
        seg_free = np.zeros(cap, np.int32)
        if old:
            segi[:old] = self._segi
            segdc[:old] = self._segdc
            syn_src[:old * M] = self._syn_src
            syn_perm[:old * M] = self._syn_perm
            syn_loc[:old * M] = self._syn_loc
            seg_free[:old] = self._seg_free
        self._segi, self._segdc, self._seg_free = segi, segdc, seg_free
        self._syn_src, self._syn_perm = syn_src, syn_perm
        self._syn_loc = syn_loc
        self._act_all = np.zeros(cap, np.int32)
        self._act_conn = np.zeros(cap, np.int32)
        self._touched = np.zeros(cap, np.int32)
        self._ctr[_k.C_NTOUCH] = 0

    def _alloc_blocks(self, nblk):
        """(Re)allocate the presynaptic index blocks (nblk in all), keeping the contents."""
        B = _kk.BLOCK
        n_old = self._blki.shape[1]
        data = np.zeros(nblk * B, np.int32)
        blki = np.full((3, nblk), -1, np.int32)
        nfree = int(self._bctr[_kk.C_NBLKFREE])
        if n_old:
            data[:n_old * B] = self._blk_data
            blki[:2, :n_old] = self._blki[:2]
            blki[2, :nfree] = self._blki[2, :nfree]
        added = np.arange(nblk - 1, n_old - 1, -1, dtype=np.int32)
        blki[2, nfree:nfree + added.size] = added
        self._bctr[_kk.C_NBLKFREE] = nfree + added.size
        self._blk_data, self._blki = data, blki

    def compute(self, active_columns, learn: bool = True) -> None:
        """One step on the active columns (any order; duplicates are an error)."""
        cols = np.asarray(active_columns, dtype=np.int64).ravel()
        cols = np.sort(cols)
        if cols.size and (cols[0] < 0 or cols[-1] >= self._cfg.column_count):
            raise ValueError(f'active columns must be in [0, {self._cfg.column_count})')
        if cols.size > 1 and np.any(cols[1:] == cols[:-1]):
            raise ValueError('active columns must be unique')
        # raw anomaly against the previous step's confident columns (NuPIC's TM region)
        confident = self.confident_columns
        self._anomaly = (float(np.sum(~np.isin(cols, confident, assume_unique=True)))
                         / cols.size) if cols.size else 0.0
        cap = self._segi.shape[0]
        # at most one new segment per column per learning pass (the step and its replays);
        # with max_segments the live count never exceeds it and freed slots are used first,
        # so the pool never needs more slots than that
        need = (self._cfg.max_lrn_backtrack + 2) * cols.size + 1
        limit = self._cfg.max_segments
        if cap - self._ctr[_k.C_HW] + self._ctr[_k.C_NFREE] < need and not (limit and
                                                                             cap >= limit):
            grow = max(2 * cap, int(self._ctr[_k.C_HW]) + need)
            self._alloc(min(grow, limit) if limit else grow)
        # each synapse added needs at most one new index block; per pass at most one update
        # per column is applied and one new or reinforced segment per column grows
        need_blk = 2 * (self._cfg.max_lrn_backtrack + 2) * cols.size * self._cfg.new_synapse_count
        if self._bctr[_kk.C_NBLKFREE] < need_blk:
            nblk = self._blki.shape[1]
            self._alloc_blocks(max(2 * nblk, nblk + need_blk))
        _k.bt_compute(cols, bool(learn), self._ip, self._fp, self._ctr, self._dens, self._rng,
                      self._lrn, self._col_on, self._segi, self._segdc, self._syn_src,
                      self._syn_perm, self._syn_loc, self._blk_data, self._blki, self._prei,
                      self._bctr, self._seg_free, self._cell_slots, self._cell_nslots, self._updi,
                      self._upd_src, self._mark, self._tmp_f, self._tmp_i, self._act_all,
                      self._act_conn, self._touched, self._col_seg, self._col_act, self._cols_hit,
                      self._cells_buf, self._cand_buf, self._inf_act, self._inf_pred,
                      self._pred_list, self._inf_pred1, self._pred1_list, self._conf,
                      self._conf_list, self._bak_act, self._bak_pred1, self._bak_pred1_list,
                      self._inf_hist, self._inf_hist_n, self._lrn_hist, self._lrn_hist_n)
        if self._bctr[_kk.C_ERROR]:
            raise RuntimeError('BacktrackingTM: presynaptic index out of blocks (a bug)')

    # how a step's activity is reset: array attribute -> its value after reset (the learned
    # segments, synapses, duty cycles and the generator are kept)
    _ACTIVITY = {'_lrn': -1, '_col_on': False, '_inf_act': 0, '_inf_pred': False,
                 '_pred_list': 0, '_inf_pred1': False, '_pred1_list': 0, '_conf': False,
                 '_conf_list': 0, '_bak_act': 0, '_bak_pred1': False, '_bak_pred1_list': 0,
                 '_inf_hist': 0, '_inf_hist_n': 0, '_lrn_hist': 0, '_lrn_hist_n': 0}
    _ACTIVITY_COUNTERS = ('C_NPRED', 'C_NPRED1', 'C_NINFH', 'C_NLRNH', 'C_NUPD', 'C_NIACT',
                          'C_SEQLEN')

    def reset(self) -> None:
        """Start of a new sequence (NuPIC's ``reset``): no active, predicted or learning cell,
        no queued update, no history; the grace counter back at ``pam_length``.  What was
        learned is kept."""
        for name, value in self._ACTIVITY.items():
            getattr(self, name)[...] = value
        for name in self._ACTIVITY_COUNTERS:
            self._ctr[getattr(_k, name)] = 0
        self._ctr[_k.C_PAM] = self._cfg.pam_length
        self._anomaly = 0.0

    # ----------------------------------------------------------------------- persistence
    def get_state(self) -> dict:
        """Every array of the state (learned and activity), for :mod:`htm_core.persistence`."""
        out = {name[1:]: value.copy() for name, value in vars(self).items()
               if isinstance(value, np.ndarray)}
        out['anomaly'] = np.array([self._anomaly])
        return out

    @classmethod
    def from_state(cls, config: 'BacktrackingTMConfig', state) -> 'BacktrackingTM':
        """Rebuild from :meth:`get_state`; ValueError when the arrays do not fit ``config``."""
        self = cls(config)
        fresh = {name[1:]: value for name, value in vars(self).items()
                 if isinstance(value, np.ndarray)}
        keys = set(state) - {'anomaly'}
        if keys != set(fresh):
            raise ValueError(f'backtracking TM state: expected arrays {sorted(fresh)}, got '
                             f'{sorted(keys)}')
        for name, value in fresh.items():
            arr = np.asarray(state[name])
            if arr.dtype != value.dtype or arr.ndim != value.ndim:
                raise ValueError(f'backtracking TM state {name!r}: expected {value.dtype} '
                                 f'with {value.ndim} dims, got {arr.dtype} {arr.shape}')
            if name not in cls._GROWING and arr.shape != value.shape:
                raise ValueError(f'backtracking TM state {name!r}: expected shape '
                                 f'{value.shape}, got {arr.shape}')
            setattr(self, '_' + name, arr.copy())
        self._anomaly = float(np.asarray(state.get('anomaly', [0.0])).reshape(-1)[0])
        try:
            self.check_invariants()
        except (AssertionError, IndexError) as exc:
            raise ValueError(f'backtracking TM state is inconsistent: {exc}') from None
        return self

    # arrays whose size grows with what was learned (the segment pool and the index blocks)
    _GROWING = frozenset({'segi', 'segdc', 'syn_src', 'syn_perm', 'syn_loc', 'seg_free',
                          'act_all', 'act_conn', 'touched', 'blki', 'blk_data'})

    # ----------------------------------------------------------------------- read-outs
    @property
    def config(self) -> BacktrackingTMConfig:
        return self._cfg

    @property
    def anomaly(self) -> float:
        """Raw anomaly of the last step: the share of its active columns that were not
        confident (predicted by a segment) after the step before."""
        return self._anomaly

    @property
    def active_cells(self) -> np.ndarray:
        """Inference active cells, sorted."""
        return np.sort(self._inf_act[:self._ctr[_k.C_NIACT]])

    @property
    def predicted_cells(self) -> np.ndarray:
        """Inference predicted cells for the next step, sorted."""
        return np.sort(self._pred_list[:self._ctr[_k.C_NPRED]])

    @property
    def predicted_columns(self) -> np.ndarray:
        return np.unique(self.predicted_cells // self._cfg.cells_per_column)

    @property
    def confident_columns(self) -> np.ndarray:
        """Columns of non-zero column confidence for the next step, sorted (int32)."""
        return np.sort(self._conf_list[1:1 + self._conf_list[0]]).astype(np.int32)

    @property
    def learn_cells(self) -> np.ndarray:
        """Learning cells of this step (at most one per column), sorted."""
        row = self._lrn[_k.L_ACT]
        return np.sort(row[row >= 0])

    @property
    def learn_predicted_cells(self) -> np.ndarray:
        row = self._lrn[_k.L_PRED]
        return np.sort(row[row >= 0])

    pam_counter = Counter(_k.C_PAM, 'Steps left in pay-attention mode (NuPIC\'s pamCounter).')
    learned_sequence_length = Counter(_k.C_SEQLEN, 'Learned sequence length, steps.')
    iteration = Counter(_k.C_IT, 'Learning iterations so far.')
    inference_backtracks = Counter(_k.C_NBT, 'Backtracks of inference so far.')
    learning_backtracks = Counter(_k.C_NLBT, 'Backtracks of learning so far.')

    def _live_segments(self):
        hw = int(self._ctr[_k.C_HW])
        return np.nonzero(self._segi[:hw, _k.SG_CELL] >= 0)[0]

    def num_segments(self, cell=None) -> int:
        segs = self._live_segments()
        if cell is None:
            return int(segs.size)
        return int(np.sum(self._segi[segs, _k.SG_CELL] == cell))

    def num_synapses(self) -> int:
        return int(self._segi[self._live_segments(), _k.SG_N].sum())

    def num_ghost_synapses(self) -> int:
        """Synapses on segments but missing from forward propagation (only under
        ``synapse_free_rule='nupic_core_0.4.10'``)."""
        return int(self._segi[self._live_segments(), _k.SG_GHOST].sum())

    @property
    def stale_frees(self) -> int:
        """Times 0.4.10's rule chose a position past a segment's end (diagnostics)."""
        return int(self._ctr[_k.C_NSTALE])

    @property
    def clamped_synapses(self) -> int:
        """New synapses dropped because a segment's pool slots were full (0.4.10 rule)."""
        return int(self._ctr[_k.C_NCLAMP])

    def segments_of_cell(self, cell) -> list:
        """Pool slots of the cell's segments, in the cell's segment order."""
        row = self._cell_slots[int(cell), :self._cell_nslots[int(cell)]]
        return [int(s) for s in row if s >= 0]

    def segment_synapses(self, segment):
        """(presynaptic cells, permanences) of a segment, sorted by presynaptic cell."""
        s = int(segment)
        n = int(self._segi[s, _k.SG_N])
        src = self._syn_src[s * self._M:s * self._M + n]
        perm = self._syn_perm[s * self._M:s * self._M + n]
        order = np.argsort(src)
        return src[order].copy(), perm[order].copy()

    def segment_cell(self, segment) -> int:
        return int(self._segi[int(segment), _k.SG_CELL])

    def check_invariants(self) -> None:
        """Raise AssertionError if the pools are inconsistent (for tests)."""
        M = self._M
        segs = self._live_segments()
        for s in segs:
            cell = self._segi[s, _k.SG_CELL]
            slot = self._segi[s, _k.SG_SLOT]
            assert self._cell_slots[cell, slot] == s
            n = self._segi[s, _k.SG_N]
            assert 0 < n <= M
            if self._cfg.synapse_free_rule == 'fixed':
                assert n <= self._cfg.max_synapses_per_segment
                assert self._segi[s, _k.SG_GHOST] == 0
            assert self._segi[s, _k.SG_GHOST] == np.sum(self._syn_loc[s * M:s * M + n] < 0)
            src = self._syn_src[s * M:s * M + n]
            assert np.unique(src).size == n, 'duplicate presynaptic cell on a segment'
            perm = self._syn_perm[s * M:s * M + n]
            assert np.all(perm > 0) and np.all(perm <= self._cfg.permanence_max)
        # the presynaptic index holds exactly the used synapse nodes, with their flags
        B = _kk.BLOCK
        conn = np.float32(self._cfg.connected_permanence)
        seen = 0
        for cell in np.nonzero(self._prei[2] > 0)[0]:
            left, b = int(self._prei[2, cell]), int(self._prei[0, cell])
            while left > 0:
                for j in range(min(B, left)):
                    e = int(self._blk_data[b * B + j])
                    node = e >> 1
                    assert self._syn_src[node] == cell
                    assert self._syn_loc[node] == b * B + j
                    assert (e & 1) == int(self._syn_perm[node] >= conn)
                    s, k = divmod(node, M)
                    assert self._segi[s, _k.SG_CELL] >= 0 and k < self._segi[s, _k.SG_N]
                    seen += 1
                left -= min(B, left)
                b = int(self._blki[0, b])
        assert seen == self.num_synapses() - self.num_ghost_synapses()
