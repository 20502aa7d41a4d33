"""Temporal Memory (the Nav-HTM paper's "temporal pooling" phases 1-3 in the modern NuPIC / BAMI
form).

One step, ``compute(active_columns, learn)``, with the segment activity of the previous step:

1. Activate cells (phase 1).  For each active column, in ascending order: if it holds *active*
   segments (>= ``activation_threshold`` connected synapses, permanence >=
   ``connected_permanence``, to the previously active cells) every cell owning one becomes active
   and a winner; otherwise the column *bursts*: all its cells become active and one winner is
   chosen -- the cell of the best *matching* segment (most active potential synapses, at least
   ``min_threshold``; ties by (cell, segment id)), else the cell with the fewest segments (ties by
   one random draw).
2. Learn (phase 3, ``learn=True`` only).  Each active segment of a predicted column, and the best
   matching segment of a bursting column, is reinforced: synapses to previously active cells
   ``+permanence_increment``, the others ``-permanence_decrement`` (clipped to [0, 1]); then it
   grows ``max_new_synapse_count - active potential synapses`` new synapses (initial permanence
   ``initial_permanence``) to previous winner cells it is not yet connected to, drawn at random.
   A bursting column without a matching segment grows a new segment on its winner cell with
   ``min(max_new_synapse_count, previous winners)`` synapses (only if there were previous
   winners).  A cell already holding ``max_segments_per_cell`` segments first loses its least
   recently used one (oldest last activation while learning, then smallest id); when the
   whole model holds more than ``max_segments - column_count`` segments after a learning
   step, the least recently used ``max_segments // 64`` segments (and more if needed) that
   the step's activity did not touch are destroyed, so the model never holds more than
   ``max_segments`` (a limit of this package, not of NuPIC or htm.core: memory and the cost
   of a step stay bounded on a stream of any length); a segment
   that would exceed ``max_synapses_per_segment`` first loses its weakest synapses not to a
   previous winner (smallest permanence, then oldest).  Matching segments in columns that did
   not become active are punished: synapses to previously active cells
   ``-predicted_segment_decrement`` (NuPIC default 0.0 = off; NuPIC suggests a little more
   than column sparsity x increment, about 0.004 for 2 % sparsity and increment 0.1; without
   it, a transition learned once keeps being predicted -- see the high-order test).
   A synapse whose permanence falls below 1e-5 is destroyed, a segment left without synapses too.
3. Predict (phase 2).  From this step's active cells (plus the external active inputs) compute
   every segment's active connected and potential synapse counts, through an inverted index
   presynaptic cell -> synapses, so the cost is the active cells' synapses only; the cells
   owning active segments are the predictive cells for the next step.

Raw anomaly score: the fraction of this step's active columns that held no predictive cell of
the previous step (0 for an empty input).  ``learn=False`` changes the activity only: no
permanence, segment, iteration or random-generator state changes (tie-break draws then come from
a throw-away copy of the generator).  ``reset()`` clears the activity (start of a new sequence).

External distal input (htm.core's ``externalPredictiveInputs``; the Nav-HTM paper's motor
efference copy):
``external_input_size`` extra presynaptic inputs, numbered ``cell_count + i`` internally.  The
external bits given with step t act as presynaptic activity of step t alongside the active cells
(``external_winners``, default the active ones, are their winners), so they take part in
predicting step t + 1 and segments learn synapses onto them.

Random numbers: SplitMix64 on one uint64 (see ``_kernels``); ``test/unit/reference_tm.py``
repeats every rule in plain Python with the same draws and is compared step by step.
"""
from dataclasses import dataclass

import numpy as np

from htm_core import _kernels as _k
from htm_core._views import ArrayView, ColumnCells, Counter
from htm_core.spatial_pooler import as_index_array, index_error

_CONNECTED_EPSILON = 1e-5


@dataclass(frozen=True)
class TemporalMemoryConfig(ColumnCells):
    """Parameters of the Temporal Memory (defaults: the Nav-HTM paper's Table 1, the
    arm-conditioning paper's Table I, NuPIC).

    Thresholds count synapses; permanences are in [0, 1]."""

    column_count: int = 2048
    cells_per_column: int = 32
    activation_threshold: int = 14
    min_threshold: int = 10
    initial_permanence: float = 0.21
    connected_permanence: float = 0.5
    permanence_increment: float = 0.1
    permanence_decrement: float = 0.1
    predicted_segment_decrement: float = 0.0
    max_new_synapse_count: int = 20
    max_segments_per_cell: int = 128
    max_synapses_per_segment: int = 64
    external_input_size: int = 0
    # live segments of the whole model at most (0 = only the per-cell limit: 2048 x 32 x 128
    # = 8.4 million segments, which an online model on surprising input fills only after
    # hours, each step dearer than the last); must exceed column_count
    max_segments: int = 2 ** 17

    def __post_init__(self):
        def need(ok, what):
            if not ok:
                raise ValueError(f'TemporalMemoryConfig: expected {what}')
        for name in ('column_count', 'cells_per_column', 'activation_threshold',
                     'min_threshold', 'max_new_synapse_count', 'max_segments_per_cell',
                     'max_synapses_per_segment'):
            v = getattr(self, name)
            need(int(v) == v and v >= 1, f'{name} a positive integer, got {v!r}')
        need(int(self.external_input_size) == self.external_input_size
             and self.external_input_size >= 0,
             f'external_input_size >= 0, got {self.external_input_size!r}')
        need(int(self.max_segments) == self.max_segments and (
            self.max_segments == 0 or self.max_segments > self.column_count),
            f'max_segments 0 or more than column_count ({self.column_count}), got '
            f'{self.max_segments!r}')
        need(self.min_threshold <= self.activation_threshold,
             f'min_threshold ({self.min_threshold}) <= activation_threshold '
             f'({self.activation_threshold})')
        need(self.column_count * self.cells_per_column + self.external_input_size < 2 ** 31,
             'fewer than 2**31 cells')
        need(self.max_synapses_per_segment < 2 ** 15,
             f'max_synapses_per_segment < 32768, got {self.max_synapses_per_segment}')
        for name in ('initial_permanence', 'connected_permanence', 'permanence_increment',
                     'permanence_decrement', 'predicted_segment_decrement'):
            v = getattr(self, name)
            need(0.0 <= v <= 1.0, f'{name} in [0, 1], got {v!r}')


class TemporalMemory:
    """Temporal Memory on flat struct-of-arrays pools (see the module docstring for the rules).

    Parameters
    ----------
    config : TemporalMemoryConfig
    seed : int
        Seed of the SplitMix64 generator used for the random tie-breaks and synapse sampling.
    """

    _SEG_INIT = 1024
    _BLK_INIT = 4096

    def __init__(self, config, seed=42, _state=None):
        if not isinstance(config, TemporalMemoryConfig):
            raise ValueError('expected a TemporalMemoryConfig')
        cfg = config
        self._cfg = cfg
        self._n_cells = cfg.cell_count
        self._n_ext = int(cfg.external_input_size)
        self._n_pre = self._n_cells + self._n_ext
        # synapse slots per segment: a power of two (segment = slot >> shift, no division)
        shift = int(np.ceil(np.log2(cfg.max_synapses_per_segment)))
        self._S = 1 << shift
        self._iprm = np.array([cfg.cells_per_column, self._n_cells, cfg.activation_threshold,
                               cfg.min_threshold, cfg.max_new_synapse_count,
                               cfg.max_segments_per_cell, cfg.max_synapses_per_segment,
                               self._n_pre, self._S, shift], np.int64)
        self._fprm = np.array([cfg.initial_permanence,
                               np.float32(cfg.connected_permanence - _CONNECTED_EPSILON),
                               cfg.permanence_increment, cfg.permanence_decrement,
                               cfg.predicted_segment_decrement], np.float32)
        n_pre = self._n_pre
        # arrays are packed by row (few kernel arguments = cheap calls); names are row views
        self._celli = np.zeros((4, self._n_cells), np.int32)
        self._cell_nseg, self._act, self._win, self._pred = self._celli
        self._prei = np.zeros((3, n_pre), np.int32)
        self._prei[:2] = -1
        self._p_head, self._p_tail, self._p_cnt = self._prei
        self._exti = np.zeros((2, max(self._n_ext, 1)), np.int32)
        self._ext_act_prev, self._ext_win_prev = self._exti
        self._marks = np.zeros((3, n_pre), np.uint8)
        self._ctr = np.zeros(_k.C_SIZE, np.int64)
        self._empty = np.zeros(0, np.int32)
        self._anomaly = 0.0
        self._alloc_segments(min(self._SEG_INIT, cfg.max_segments) if cfg.max_segments
                             else self._SEG_INIT)
        self._alloc_blocks(self._BLK_INIT)
        if _state is None:
            self._rng = np.array([np.random.SeedSequence(seed).generate_state(1, np.uint64)[0]],
                                 np.uint64)
        else:
            self._load(_state)

    # ------------------------------------------------------------------------- capacity
    def _alloc_segments(self, cap):
        """(Re)allocate the segment pools with capacity cap, keeping the contents."""
        S = self._S
        old = getattr(self, '_segi', None)
        n_old = 0 if old is None else old.shape[1]
        segi = np.zeros((8, cap), np.int32)
        segi[0] = -1
        seg_last = np.zeros(cap, np.int64)
        syni = np.zeros((2, cap * S), np.int32)
        syn_perm = np.zeros(cap * S, np.float32)
        if n_old:
            segi[:, :n_old] = self._segi
            seg_last[:n_old] = self._seg_last
            syni[:, :n_old * S] = self._syni
            syn_perm[:n_old * S] = self._syn_perm
        self._segi, self._seg_last, self._syni, self._syn_perm = segi, seg_last, syni, syn_perm
        (self._seg_cell, self._seg_nsyn, self._seg_free, self._seg_npot, self._seg_nconn,
         self._aseg, self._mseg, self._touched) = segi
        self._syn_pre, self._syn_loc = syni

    def _alloc_blocks(self, nblk):
        old = getattr(self, '_blki', None)
        n_old = 0 if old is None else old.shape[1]
        data = np.zeros(nblk * _k.BLOCK, np.int32)
        blki = np.full((3, nblk), -1, np.int32)
        if n_old:
            data[:n_old * _k.BLOCK] = self._blk_data
            blki[:2, :n_old] = self._blki[:2]
            nfree = int(self._ctr[_k.C_NBLKFREE])
            blki[2, :nfree] = self._blki[2, :nfree]
        else:
            nfree = 0
        added = np.arange(nblk - 1, n_old - 1, -1, dtype=np.int32)
        blki[2, nfree:nfree + added.size] = added
        self._ctr[_k.C_NBLKFREE] = nfree + added.size
        self._blk_data, self._blki = data, blki
        self._blk_next, self._blk_prev, self._blk_free = blki

    def _ensure_capacity(self, n_cols):
        ctr = self._ctr
        cap = self._segi.shape[1]
        if cap - ctr[_k.C_HW] + ctr[_k.C_NSEGFREE] < n_cols:
            grow = max(2 * cap, int(ctr[_k.C_HW]) + n_cols)
            limit = self._cfg.max_segments      # live segments never exceed it
            self._alloc_segments(max(min(grow, limit), int(ctr[_k.C_HW]) + n_cols)
                                 if limit else grow)
        need_blk = (int(ctr[_k.C_NASEG]) + n_cols) * self._cfg.max_new_synapse_count
        if ctr[_k.C_NBLKFREE] < need_blk:
            nblk = self._blki.shape[1]
            self._alloc_blocks(max(2 * nblk, nblk + need_blk))

    # -------------------------------------------------------------------------- compute
    def compute(self, active_columns, learn=True, external_active=None, external_winners=None):
        """One TM step.

        Parameters
        ----------
        active_columns : array of int
            Sorted unique column indices (< column_count), e.g. the SP output.
        learn : bool
            Reinforce, punish, grow and create (phase 3).
        external_active, external_winners : array of int, optional
            Sorted unique indices (< external_input_size) of the active and winner external
            distal inputs of this step; winners default to the active ones.
        """
        # without external input the kernel checks the columns first (no separate call)
        cols = as_index_array(active_columns, self._cfg.column_count, 'active_columns',
                              check=external_active is not None)
        if external_active is None:
            if external_winners is not None:
                raise ValueError('external_winners: expected external_active as well')
            ext_a = ext_w = self._empty
        else:
            if self._n_ext == 0:
                raise ValueError('external_active: expected external_input_size > 0 in the '
                                 'config')
            ext_a = as_index_array(external_active, self._n_ext, 'external_active')
            if external_winners is None:
                ext_w = ext_a
            else:
                ext_w = as_index_array(external_winners, self._n_ext, 'external_winners')
                if np.setdiff1d(ext_w, ext_a).size:
                    raise ValueError('external_winners: expected a subset of external_active')
        if learn:
            self._ensure_capacity(cols.shape[0])
        n_correct = _k.tm_compute(cols, learn, ext_a, ext_w, self._iprm, self._fprm, self._rng,
                                  self._ctr, self._segi, self._seg_last, self._syni,
                                  self._syn_perm, self._blk_data, self._blki, self._prei,
                                  self._marks, self._celli, self._exti)
        if n_correct < 0:
            if n_correct == -3:
                raise RuntimeError('TemporalMemory: internal capacity exceeded (a bug)')
            index_error(-n_correct, cols, self._cfg.column_count, 'active_columns')
        n = cols.shape[0]
        self._anomaly = 0.0 if n == 0 else 1.0 - n_correct / n
        limit = self._cfg.max_segments
        if learn and limit and self._ctr[_k.C_NSEG] > limit - self._cfg.column_count:
            # the next step grows at most one segment per column: room for it, and a batch
            # more so that the scan runs once per many steps
            excess = int(self._ctr[_k.C_NSEG]) - (limit - self._cfg.column_count)
            _k.tm_free_oldest(excess + limit // 64, self._iprm, self._ctr, self._segi,
                              self._seg_last, self._syni, self._blk_data, self._blki,
                              self._prei, self._celli)

    def reset(self):
        """Forget the activity (start of a new sequence); learned connections stay."""
        ctr = self._ctr
        for j in range(int(ctr[_k.C_NTOUCH])):
            s = self._touched[j]
            self._seg_npot[s] = 0
            self._seg_nconn[s] = 0
        for key in (_k.C_NACT, _k.C_NWIN, _k.C_NASEG, _k.C_NMSEG, _k.C_NEXTACT,
                    _k.C_NEXTWIN, _k.C_NTOUCH, _k.C_NPRED, _k.C_NCORRECT):
            ctr[key] = 0
        self._anomaly = 0.0

    _ACTIVITY_COUNTERS = (_k.C_NACT, _k.C_NWIN, _k.C_NASEG, _k.C_NMSEG, _k.C_NEXTACT,
                          _k.C_NEXTWIN, _k.C_NTOUCH, _k.C_NPRED, _k.C_NCORRECT)

    def activity_snapshot(self):
        """A copy of the activity (active, winner and predictive cells, segment activity,
        external inputs, anomaly) for :meth:`restore_activity`; connections are not copied."""
        ctr = self._ctr
        touched = self._touched[:int(ctr[_k.C_NTOUCH])].copy()
        return {
            'counters': ctr[list(self._ACTIVITY_COUNTERS)].copy(),
            'iteration': int(ctr[_k.C_ITER]), 'anomaly': self._anomaly,
            'act': self._act[:int(ctr[_k.C_NACT])].copy(),
            'win': self._win[:int(ctr[_k.C_NWIN])].copy(),
            'pred': self._pred[:int(ctr[_k.C_NPRED])].copy(),
            'aseg': self._aseg[:int(ctr[_k.C_NASEG])].copy(),
            'mseg': self._mseg[:int(ctr[_k.C_NMSEG])].copy(),
            'touched': touched, 'npot': self._seg_npot[touched].copy(),
            'nconn': self._seg_nconn[touched].copy(), 'ext': self._exti.copy(),
        }

    def restore_activity(self, snap):
        """Put back an :meth:`activity_snapshot`; only valid while no learning step ran since
        (segments may have changed), else ValueError."""
        if snap['iteration'] != int(self._ctr[_k.C_ITER]):
            raise ValueError('restore_activity: expected a snapshot taken after the last '
                             'learning step')
        self.reset()
        for key, v in zip(self._ACTIVITY_COUNTERS, snap['counters']):
            self._ctr[key] = v
        for name in ('act', 'win', 'pred', 'aseg', 'mseg', 'touched'):
            arr = snap[name]
            getattr(self, '_' + name)[:arr.shape[0]] = arr
        self._seg_npot[snap['touched']] = snap['npot']
        self._seg_nconn[snap['touched']] = snap['nconn']
        self._exti[:] = snap['ext']
        self._anomaly = snap['anomaly']

    def set_active_cells(self, active_cells, winner_cells=None):
        """Make ``active_cells`` (sorted unique cell indices) the activity of the last step,
        with ``winner_cells`` (default: the active ones) as its winners and no external
        input, and compute the predictions they make (phase 2): an inference-only state
        change, as :meth:`compute` with ``learn=False`` leaves it (no permanence, segment,
        iteration or generator change).  The next ``compute`` continues from it."""
        act = as_index_array(active_cells, self._n_cells, 'active_cells')
        win = act if winner_cells is None else as_index_array(winner_cells, self._n_cells,
                                                              'winner_cells')
        ctr = self._ctr
        self._act[:act.shape[0]] = act
        ctr[_k.C_NACT] = act.shape[0]
        self._win[:win.shape[0]] = win
        ctr[_k.C_NWIN] = win.shape[0]
        ctr[_k.C_NEXTACT] = 0
        ctr[_k.C_NEXTWIN] = 0
        _k.tm_predict(self._iprm, ctr, self._segi, self._seg_last, self._blk_data, self._blki,
                      self._prei, self._celli, self._exti)

    # ------------------------------------------------------------------------ inspection
    @property
    def config(self):
        return self._cfg

    active_cells = ArrayView('_act', 'Active cells of the last step, sorted.', _k.C_NACT)
    winner_cells = ArrayView('_win', 'Winner cells of the last step, sorted.', _k.C_NWIN)
    predictive_cells = ArrayView('_pred', 'Cells predicted for the next step (owners of '
                                 'active segments), sorted.', _k.C_NPRED)

    @property
    def predicted_columns(self):
        """Columns holding a predictive cell, i.e. predicted for the next step."""
        cols = (self.predictive_cells // self._cfg.cells_per_column).astype(np.int32)
        if cols.size > 1:             # the cells are sorted: keep the first of each run
            keep = np.empty(cols.size, dtype=bool)
            keep[0] = True
            np.not_equal(cols[1:], cols[:-1], out=keep[1:])
            cols = cols[keep]
        return cols

    active_segments = ArrayView('_aseg', 'Ids of the active segments, sorted by (cell, id).',
                                _k.C_NASEG)
    matching_segments = ArrayView('_mseg', 'Ids of the matching segments, sorted by (cell, '
                                  'id).', _k.C_NMSEG)

    @property
    def anomaly(self):
        """Raw anomaly score of the last step, in [0, 1]."""
        return self._anomaly

    iteration = Counter(_k.C_ITER, 'Learning steps so far (inference steps do not count).')

    def num_segments(self, cell=None):
        if cell is None:
            return int(self._ctr[_k.C_NSEG])
        return int(self._cell_nseg[cell])

    def num_synapses(self):
        return int(self._ctr[_k.C_NSYN])

    def segment_cell(self, segment):
        return int(self._seg_cell[segment])

    def matching_segment_overlaps(self):
        """(segment ids, owner cells, active potential synapses) of the matching segments.

        All int32 arrays of the same length, sorted by (cell, id): the counts are the numbers of
        synapses of any permanence to the cells active in the last ``compute`` (the matching
        overlap); NuPIC's column confidence thresholds them at the activation threshold.
        """
        segs = np.asarray(self.matching_segments, dtype=np.int32)
        return (segs, self._seg_cell[segs].astype(np.int32),
                self._seg_npot[segs].astype(np.int32))

    def segment_synapses(self, segment):
        """(presynaptic cells int32, permanences float32) of one live segment, creation order."""
        n = int(self._seg_nsyn[segment])
        a = segment * self._S
        return self._syn_pre[a:a + n].copy(), self._syn_perm[a:a + n].copy()

    def segments_of_cell(self, cell):
        hw = int(self._ctr[_k.C_HW])
        return np.flatnonzero(self._seg_cell[:hw] == cell).astype(np.int32)

    # ------------------------------------------------------------------------ persistence
    def get_state(self):
        """Arrays that let ``from_state`` continue bit-identically (no objects, no pickle).

        Keys starting with ``activity_`` hold the activity (changed by every compute); the
        other keys hold the learned connections, counters and the random generator."""
        ctr = self._ctr
        hw = int(ctr[_k.C_HW])
        S = self._S
        n_touch = int(ctr[_k.C_NTOUCH])
        return {
            'seg_cell': self._seg_cell[:hw].copy(),
            'seg_nsyn': self._seg_nsyn[:hw].copy(),
            'seg_last': self._seg_last[:hw].copy(),
            'seg_free': self._seg_free[:int(ctr[_k.C_NSEGFREE])].copy(),
            'syn_pre': self._syn_pre[:hw * S].copy(),
            'syn_perm': self._syn_perm[:hw * S].copy(),
            'counters': np.array([ctr[_k.C_ITER]], np.int64),
            'rng': self._rng.copy(),
            'activity_cells': self._act[:ctr[_k.C_NACT]].copy(),
            'activity_winners': self._win[:ctr[_k.C_NWIN]].copy(),
            'activity_ext_active': self._ext_act_prev[:ctr[_k.C_NEXTACT]].copy(),
            'activity_ext_winners': self._ext_win_prev[:ctr[_k.C_NEXTWIN]].copy(),
            'activity_active_segments': self._aseg[:ctr[_k.C_NASEG]].copy(),
            'activity_matching_segments': self._mseg[:ctr[_k.C_NMSEG]].copy(),
            'activity_touched': self._touched[:n_touch].copy(),
            'activity_touched_npot': self._seg_npot[self._touched[:n_touch]].copy(),
            'activity_touched_nconn': self._seg_nconn[self._touched[:n_touch]].copy(),
            'activity_predictive': self._pred[:ctr[_k.C_NPRED]].copy(),
            'activity_anomaly': np.array([self._anomaly, ctr[_k.C_NCORRECT]], np.float64),
        }

    @classmethod
    def from_state(cls, config, state):
        """Rebuild a TemporalMemory from ``get_state()`` output and its config."""
        return cls(config, _state=state)

    def _load(self, st):
        S = self._S
        keys = ('seg_cell', 'seg_nsyn', 'seg_last', 'seg_free', 'syn_pre', 'syn_perm',
                'counters', 'rng', 'activity_cells', 'activity_winners', 'activity_ext_active',
                'activity_ext_winners', 'activity_active_segments',
                'activity_matching_segments', 'activity_touched', 'activity_touched_npot',
                'activity_touched_nconn', 'activity_predictive', 'activity_anomaly')
        for key in keys:
            if key not in st:
                raise ValueError(f'TM state: expected key {key!r}')
        seg_cell = np.asarray(st['seg_cell'], np.int32)
        hw = seg_cell.shape[0]
        seg_nsyn = np.asarray(st['seg_nsyn'], np.int32)
        syn_pre = np.asarray(st['syn_pre'], np.int32)
        if seg_nsyn.shape != (hw,) or syn_pre.shape != (hw * S,) or \
                np.shape(st['syn_perm']) != (hw * S,) or np.shape(st['seg_last']) != (hw,):
            raise ValueError(f'TM state: expected per-segment arrays of {hw} segments with '
                             f'{S} synapse slots for this config')
        if hw and (seg_cell.max() >= self._n_cells or seg_nsyn.max() > S):
            raise ValueError('TM state: segments do not fit this config')
        live = seg_cell >= 0
        if live.any():
            pres = syn_pre.reshape(hw, S)
            used = np.arange(S)[None, :] < seg_nsyn[:, None]
            if pres[used].size and pres[used].max() >= self._n_pre:
                raise ValueError(f'TM state: expected presynaptic cells < {self._n_pre}')
        cap = max(self._SEG_INIT, 1 << int(np.ceil(np.log2(max(hw, 1)))))
        self._segi = None
        self._alloc_segments(cap)
        self._seg_cell[:hw] = seg_cell
        self._seg_nsyn[:hw] = seg_nsyn
        self._seg_last[:hw] = np.asarray(st['seg_last'], np.int64)
        free = np.asarray(st['seg_free'], np.int32)
        self._seg_free[:free.size] = free
        self._syn_pre[:hw * S] = syn_pre
        self._syn_perm[:hw * S] = np.asarray(st['syn_perm'], np.float32)
        ctr = self._ctr
        ctr[:] = 0
        ctr[_k.C_HW] = hw
        ctr[_k.C_NSEGFREE] = free.size
        ctr[_k.C_ITER] = int(np.asarray(st['counters'])[0])
        ctr[_k.C_NSEG] = int(live.sum())
        ctr[_k.C_NSYN] = int(seg_nsyn[live].sum())
        self._cell_nseg[:] = np.bincount(seg_cell[live], minlength=self._n_cells)
        # presynaptic inverted index, rebuilt (its order does not affect any result)
        n_syn = int(ctr[_k.C_NSYN])
        self._blki = None
        self._alloc_blocks(max(self._BLK_INIT, 2 * (n_syn // _k.BLOCK + self._n_pre // 64)))
        self._p_head[:] = -1
        self._p_tail[:] = -1
        self._p_cnt[:] = 0
        _k.tm_rebuild_index(hw, S, self._fprm[1], self._segi, self._syni, self._syn_perm,
                            self._blk_data, self._blki, self._prei, ctr)
        if ctr[_k.C_ERROR]:
            self._blki = None
            self._alloc_blocks(2 * (n_syn + self._n_pre))
            ctr[_k.C_ERROR] = 0
            self._p_head[:] = -1
            self._p_tail[:] = -1
            self._p_cnt[:] = 0
            _k.tm_rebuild_index(hw, S, self._fprm[1], self._segi, self._syni, self._syn_perm,
                                self._blk_data, self._blki, self._prei, ctr)
        self._rng = np.array(st['rng'], np.uint64).reshape(1)

        def put(name, buf, ckey, offset=0):
            v = np.asarray(st[name], np.int32)
            buf[:v.size] = v
            ctr[ckey] = v.size
        put('activity_cells', self._act, _k.C_NACT)
        put('activity_winners', self._win, _k.C_NWIN)
        put('activity_ext_active', self._ext_act_prev, _k.C_NEXTACT)
        put('activity_ext_winners', self._ext_win_prev, _k.C_NEXTWIN)
        put('activity_active_segments', self._aseg, _k.C_NASEG)
        put('activity_matching_segments', self._mseg, _k.C_NMSEG)
        put('activity_predictive', self._pred, _k.C_NPRED)
        touched = np.asarray(st['activity_touched'], np.int32)
        self._touched[:touched.size] = touched
        ctr[_k.C_NTOUCH] = touched.size
        self._seg_npot[touched] = np.asarray(st['activity_touched_npot'], np.int32)
        self._seg_nconn[touched] = np.asarray(st['activity_touched_nconn'], np.int32)
        anomaly = np.asarray(st['activity_anomaly'], np.float64)
        self._anomaly = float(anomaly[0])
        ctr[_k.C_NCORRECT] = int(anomaly[1])
