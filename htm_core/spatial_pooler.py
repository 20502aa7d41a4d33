"""Spatial Pooler (the Nav-HTM paper's "Materials and methods", eq. 3-6; NuPIC / BAMI for the
rest).

One step, ``compute(active_input, learn)``:

1. Overlap (eq. 3): for each column, the number of *connected* potential synapses (permanence
   >= ``syn_perm_connected``) on active input bits: the active bits' rows of an input-major
   connected *bit* matrix (one bit per column, 256 bytes per input for 2048 columns) are added
   into bit-sliced binary counters, 64 columns per word operation, so a step costs the active
   rows only and the matrix stays in cache.
2. Eq. 3 again: a column with overlap < ``stimulus_threshold`` (ol_min) or 0 scores 0, otherwise
   ``bf_c * overlap`` while learning (NuPIC boosts during learning only; inference uses the raw
   overlap, so a frozen SP maps an input to one output).
3. Inhibition (eq. 4): global -- the ``num_active_columns_per_inh_area`` best scores among the
   eligible columns, exactly that many when enough are eligible (without boosting a radix
   select straight on the counters' bit planes; the per-column counts are unpacked only when
   learning or asked for); local -- a column wins when fewer
   than ``round(density * (neighbours + 1))`` neighbours within the inhibition radius score
   higher.  Ties are broken by a fixed random rank per column drawn at construction (NuPIC's old
   ``tieBreaker`` idea, made exact), so no index range is favoured and results are repeatable.
4. Learning (only with ``learn=True``, NuPIC's order): eq. 5 on the potential synapses of every
   active column (+``syn_perm_active_inc`` on active bits, -``syn_perm_inactive_dec`` on the
   others), clip to [0, 1], raise the whole pool by ``syn_perm_below_stimulus_inc`` until at least
   ``stimulus_threshold`` synapses are connected, trim permanences below
   ``syn_perm_active_inc / 2`` to 0; duty cycles (moving averages over
   ``min(duty_cycle_period, iteration)`` steps) of "overlap > 0" and "active"; bump every column
   whose overlap duty cycle is below its minimum by ``syn_perm_below_stimulus_inc``; boost factors
   (eq. 6 top): ``'linear'`` -- the Nav-HTM paper's Fig. 4, from (0, ``max_boost``) to (ADC_min,
   1), 1 above;
   ``'exponential'`` -- ``exp((target density - duty cycle) * boost_strength)``; ``'none'``.
   Every ``update_period`` learning steps: the minimum duty cycles (``min_pct_*`` times the
   largest duty cycle globally or in the neighbourhood) and the inhibition radius (eq. 6 bottom).

Topology: the input is one-dimensional (``input_size`` bits).  Column ``c`` (flat, row-major
index) is centred over input bit ``floor((c + 0.5) * input_size / num_columns)``; its potential
pool is ``round(potential_pct * n)`` bits drawn from the ``2 * potential_radius + 1`` bits around
that centre (wrapping around the ends with ``wrap_around``; the whole input when
``potential_radius`` is -1 or covers it).  Permanences start NuPIC's way: half of the pool
connected, uniform in [connected, 1], the rest uniform in [0, connected), rounded to 1e-5.
Inhibition neighbourhoods are hypercubes in ``column_dimensions``.  Eq. 6's radius
``(CS_avg * PI_col - 1) / 2`` uses the mean connected span CS_avg (input bits) and
PI_col = num_columns / input_size; with D column dimensions the CS_avg * PI_col columns are read
as a hypercube of side ``(CS_avg * PI_col) ** (1 / D)`` (identical to NuPIC for D = 1).

Data layout (for speed; results are exactly those of NuPIC's dense update, checked against
``test/unit/reference_sp.py``): each column keeps a compact contiguous list of its nonzero
synapses (input, float32 permanence, connected flag), mirrored by the input-major pool matrix
(position in the pool, connected flag) and the connected bit matrix, both updated where a flag
changes; zero synapses are implicit, because eq. 5
leaves a zero synapse on an inactive bit at exactly zero.  Learning a column therefore streams
its nonzero list and looks its active bits up in the pool matrix rows the overlap just read.
With the stimulus threshold as the eligibility rule a winning column always keeps >= threshold
connected synapses, so the raise-to-threshold step acts at construction (and stays in place
for exactness).

``nupic_exact=True`` reproduces nupic.core 0.4.10's SpatialPooler bit for bit (checked
against nupic.core itself, see docs/htm_core_and_nab.md): pools and permanences drawn from
nupic.core's generator in its order (:meth:`SpatialPooler._init_pools_nupic`), ties of global
inhibition to the higher column index, a synapse connected at permanence >=
``syn_perm_connected`` exactly (no epsilon), float32 duty cycles and minima, and with
stimulus threshold 0 zero-overlap columns filling the places that columns with overlap leave
(highest index first).  It covers
the configurations NuPIC ran for NAB (global inhibition, no boosting); boost factors and the
local rules keep this package's float64 arithmetic.

The Nav-HTM paper's Table 1 reading: Th_per = 0.2 ("threshold for the permanence of potential
synapse") is
``syn_perm_connected``, the value the speed benchmark also uses; Th_syn_per = 0.1 equals
NuPIC's old default ``synPermConnected`` and is the alternative reading (set
``syn_perm_connected=0.1`` to follow it).  The "minimum active duty cycle 0.001" is
``min_pct_active_duty_cycles`` (and NuPIC's ``min_pct_overlap_duty_cycles`` default).
"""
from dataclasses import dataclass

import numpy as np

from htm_core._views import ArrayView, Attribute, read_only
from htm_core import _kernels as _k
from htm_core.nupic_random import NupicRandom, real64, sample_into

_PERMANENCE_EPSILON = 1e-6
_BOOST_MODES = ('linear', 'exponential', 'none')
_MASK64 = (1 << 64) - 1


@dataclass(frozen=True)
class SpatialPoolerConfig:
    """Parameters of the Spatial Pooler (defaults: the Nav-HTM paper's Table 1 / the speed
    benchmark).

    Permanences are in [0, 1]; duty cycles are fractions of steps; periods are in steps."""

    input_size: int = 1024
    column_dimensions: tuple = (64, 32)
    potential_radius: int = 16
    potential_pct: float = 0.8
    global_inhibition: bool = True
    num_active_columns_per_inh_area: int = 40
    local_area_density: float = 0.0
    stimulus_threshold: int = 5
    syn_perm_connected: float = 0.2
    syn_perm_active_inc: float = 0.05
    syn_perm_inactive_dec: float = 0.05
    syn_perm_below_stimulus_inc: float = 0.02     # NuPIC: syn_perm_connected / 10
    min_pct_overlap_duty_cycles: float = 0.001
    min_pct_active_duty_cycles: float = 0.001     # ADC_min of the linear boost (Fig. 4)
    duty_cycle_period: int = 500
    boost_mode: str = 'linear'
    max_boost: float = 2.0
    boost_strength: float = 0.0
    update_period: int = 50
    wrap_around: bool = True
    nupic_exact: bool = False     # nupic.core 0.4.10's draws and float32 arithmetic (below)

    def __post_init__(self):
        dims = tuple(int(d) for d in np.atleast_1d(self.column_dimensions))
        object.__setattr__(self, 'column_dimensions', dims)

        def need(ok, what):
            if not ok:
                raise ValueError(f'SpatialPoolerConfig: expected {what}')
        need(int(self.input_size) == self.input_size and self.input_size > 0,
             f'input_size a positive integer, got {self.input_size!r}')
        need(len(dims) > 0 and all(d > 0 for d in dims),
             f'column_dimensions positive integers, got {self.column_dimensions!r}')
        need(int(self.potential_radius) == self.potential_radius and self.potential_radius >= -1,
             f'potential_radius -1 or >= 0, got {self.potential_radius!r}')
        need(0.0 < self.potential_pct <= 1.0,
             f'potential_pct in (0, 1], got {self.potential_pct!r}')
        n_cols = int(np.prod(dims))
        need(0 <= self.num_active_columns_per_inh_area <= n_cols,
             f'num_active_columns_per_inh_area in [0, {n_cols}], got '
             f'{self.num_active_columns_per_inh_area!r}')
        need(0.0 <= self.local_area_density <= 0.5,
             f'local_area_density in [0, 0.5], got {self.local_area_density!r}')
        need((self.num_active_columns_per_inh_area > 0) != (self.local_area_density > 0),
             'exactly one of num_active_columns_per_inh_area and local_area_density > 0')
        if self.num_active_columns_per_inh_area == 0:
            need(int(self.local_area_density * n_cols) >= 1,
                 'local_area_density * number of columns >= 1')
        need(self.stimulus_threshold >= 0,
             f'stimulus_threshold >= 0, got {self.stimulus_threshold!r}')
        need(0.0 < self.syn_perm_connected < 1.0,
             f'syn_perm_connected in (0, 1), got {self.syn_perm_connected!r}')
        for name in ('syn_perm_active_inc', 'syn_perm_inactive_dec',
                     'syn_perm_below_stimulus_inc'):
            v = getattr(self, name)
            need(0.0 <= v <= 1.0, f'{name} in [0, 1], got {v!r}')
        need(self.syn_perm_active_inc / 2.0 < self.syn_perm_connected,
             'syn_perm_active_inc / 2 (the trim threshold) < syn_perm_connected')
        for name in ('min_pct_overlap_duty_cycles', 'min_pct_active_duty_cycles'):
            v = getattr(self, name)
            need(0.0 <= v <= 1.0, f'{name} in [0, 1], got {v!r}')
        need(self.duty_cycle_period >= 1,
             f'duty_cycle_period >= 1, got {self.duty_cycle_period!r}')
        need(self.boost_mode in _BOOST_MODES,
             f'boost_mode one of {_BOOST_MODES}, got {self.boost_mode!r}')
        need(self.max_boost >= 1.0, f'max_boost >= 1, got {self.max_boost!r}')
        need(self.boost_strength >= 0.0, f'boost_strength >= 0, got {self.boost_strength!r}')
        need(self.update_period >= 1, f'update_period >= 1, got {self.update_period!r}')

    @property
    def num_columns(self):
        return int(np.prod(self.column_dimensions))


def as_index_array(values, size, name, check=True):
    """Sorted unique int32 indices < size from an index array, a dense bool array of length
    size, or an SDR-like object with ``sparse`` and a width (``size``/``width``).

    Raises ValueError naming what was expected.  ``check=False`` leaves the order and range
    check of an int32 array to the caller (a kernel that runs ``check_indices`` first; its
    code goes to ``index_error``)."""
    if type(values) is np.ndarray and values.dtype == np.int32 and values.ndim == 1:
        arr = values
    elif not isinstance(values, np.ndarray) and hasattr(values, 'sparse'):
        width = getattr(values, 'size', getattr(values, 'width', size))
        if int(width) != size:
            raise ValueError(f'{name}: expected an SDR of width {size}, got width {width}')
        return as_index_array(values.sparse, size, name, check)
    else:
        arr = np.asarray(values)
        if arr.dtype == np.bool_:
            if arr.ndim != 1 or arr.shape[0] != size:
                raise ValueError(f'{name}: expected a dense bool array of length {size}, '
                                 f'got shape {arr.shape}')
            arr = np.flatnonzero(arr).astype(np.int32)
        else:
            if arr.ndim != 1:
                raise ValueError(f'{name}: expected a 1-D array of indices, got shape '
                                 f'{arr.shape}')
            if arr.size == 0:
                arr = arr.astype(np.int32)
            elif not np.issubdtype(arr.dtype, np.integer):
                raise ValueError(f'{name}: expected integer indices, got dtype {arr.dtype}')
            else:
                if arr.min() < 0 or arr.max() >= size:
                    raise ValueError(f'{name}: expected indices in [0, {size}), got range '
                                     f'[{arr.min()}, {arr.max()}]')
                arr = arr.astype(np.int32)
    if not arr.flags.c_contiguous:
        arr = np.ascontiguousarray(arr)
    if check:
        index_error(_k.check_indices(arr, size), arr, size, name)
    return arr


def index_error(code, arr, size, name):
    """Raise the ValueError of a ``check_indices`` code (nothing for 0)."""
    if code == 1:
        raise ValueError(f'{name}: expected indices in [0, {size}), got range '
                         f'[{arr.min()}, {arr.max()}]')
    if code == 2:
        raise ValueError(f'{name}: expected strictly increasing (sorted, unique) indices')


def neighborhood_offsets(dims, radius, wrap):
    """Offset vectors (int64, shape (M, D)) of the hypercube of the given radius around a
    column, itself excluded; with wrap each coordinate appears once even if 2r+1 > dim."""
    per_dim = []
    for d in dims:
        if wrap and 2 * radius + 1 >= d:
            per_dim.append(np.arange(d))
        else:
            r = min(radius, d - 1)
            per_dim.append(np.arange(-r, r + 1))
    grid = np.stack(np.meshgrid(*per_dim, indexing='ij'), -1).reshape(-1, len(dims))
    return np.ascontiguousarray(grid[np.any(grid != 0, axis=1)], dtype=np.int64)


class SpatialPooler:
    """Spatial Pooler on flat arrays (see the module docstring for the rules).

    Parameters
    ----------
    config : SpatialPoolerConfig
    seed : int
        Seed of the numpy Generator that draws potential pools, initial permanences and the
        tie-break ranks (the only randomness).
    """

    def __init__(self, config, seed=42, _state=None):
        if not isinstance(config, SpatialPoolerConfig):
            raise ValueError('expected a SpatialPoolerConfig')
        self._cfg = config
        self._n_cols = config.num_columns
        self._n_in = int(config.input_size)
        self._dims = np.asarray(config.column_dimensions, dtype=np.int64)
        eps = 0.0 if config.nupic_exact else _PERMANENCE_EPSILON
        self._conn_thr = np.float32(np.float32(config.syn_perm_connected) - eps)
        self._trim_thr = np.float32(config.syn_perm_active_inc / 2.0)
        self._fprm = np.array([config.syn_perm_active_inc, config.syn_perm_inactive_dec,
                               config.syn_perm_below_stimulus_inc, self._conn_thr,
                               self._trim_thr], dtype=np.float32)
        self._stim = int(config.stimulus_threshold)
        C = self._n_cols
        if _state is None:
            self._rng = np.random.Generator(np.random.PCG64(seed))
            if config.nupic_exact:
                self._init_pools_nupic(seed)
            else:
                self._init_pools()
            self._odc = np.zeros(C)
            self._adc = np.zeros(C)
            self._min_odc = np.zeros(C)
            self._min_adc = np.zeros(C)
            self._bf = np.ones(C)
            self._iteration = 0
            self._overlaps = np.zeros(C, np.int32)
            self._boosted = np.zeros(C)
            self._active = np.zeros(0, np.int32)
            self._build_index()
            for c in range(C):      # NuPIC: raise to the stimulus threshold, trim, clip
                a, b = self._col_start[c], self._col_start[c + 1]
                vals = self._perm_full[a:b].copy()
                _k.sp_full_update_column(c, vals, True, self._stim, self._fprm[2],
                                         self._conn_thr, self._trim_thr, self._col_start,
                                         self._col_nz, self._pot_input, self._cinp,
                                         self._cperm, self._cconn, self._posm, self._bits,
                                         self._conn_count)
            del self._perm_full
            self._inh_radius = 0
            self._update_inhibition_radius()
        else:
            self._load(_state)
        self._delta = np.full(self._n_in, -np.float32(config.syn_perm_inactive_dec), np.float32)
        self._marks = np.zeros((2, max(C, self._n_in)), np.uint8)   # column / input scratch
        pool = int(np.diff(self._col_start).max())
        self._vals = np.zeros(pool, np.float32)
        self._rec_inp = np.zeros(pool, np.int32)
        self._rec_val = np.zeros(pool, np.float32)
        self._pack()
        self._no_offsets = np.zeros((0, self._dims.size), np.int64)
        self._step_key = None
        self._boosted_valid = True
        self._overlaps_valid = True

    # ----------------------------------------------------------------------------- building
    def _hood(self, c):
        """Input bits within the potential radius of column c's centre (sorted)."""
        cfg = self._cfg
        N, r = self._n_in, int(cfg.potential_radius)
        if r < 0 or 2 * r + 1 >= N:
            return np.arange(N)
        center = int(np.floor((c + 0.5) * N / self._n_cols))
        if cfg.wrap_around:
            return np.unique((center + np.arange(-r, r + 1)) % N)
        return np.arange(max(0, center - r), min(N - 1, center + r) + 1)

    def _set_pool_sizes(self, sizes):
        """Column pool offsets from the pool sizes; a pool smaller than the stimulus
        threshold raises."""
        if sizes.min() < self._stim:
            c = int(np.argmin(sizes))
            raise ValueError(f'SpatialPoolerConfig: expected stimulus_threshold '
                             f'({self._stim}) <= potential pool size ({sizes[c]}) of column '
                             f'{c}; raise potential_radius or potential_pct')
        self._col_start = np.zeros(sizes.size + 1, np.int64)
        np.cumsum(sizes, out=self._col_start[1:])

    def _init_pools(self):
        cfg = self._cfg
        C = self._n_cols
        sizes = np.array([int(self._hood(c).size * cfg.potential_pct + 0.5) for c in range(C)],
                         np.int64)
        self._set_pool_sizes(sizes)
        n_syn = int(self._col_start[-1])
        self._pot_input = np.empty(n_syn, np.int32)
        self._perm_full = np.empty(n_syn, np.float32)
        thr = cfg.syn_perm_connected
        for c in range(C):
            a, n_pot = self._col_start[c], sizes[c]
            pot = np.sort(self._rng.choice(self._hood(c), size=n_pot, replace=False))
            u = self._rng.random(n_pot)
            v = self._rng.random(n_pot)
            p = np.where(u <= 0.5, thr + (1.0 - thr) * v, thr * v)
            p = np.floor(p * 100000.0) / 100000.0
            p[p < cfg.syn_perm_active_inc / 2.0] = 0.0
            self._pot_input[a:a + n_pot] = pot
            self._perm_full[a:a + n_pot] = p
        self._tie_rank = self._rng.permutation(C).astype(np.int32)

    def _init_pools_nupic(self, seed):
        """Pools and permanences drawn as nupic.core 0.4.10's SpatialPooler::initialize drew
        them from ``nupic::Random(seed)`` (:mod:`htm_core.nupic_random`), float32 as there:

        * one ``real64`` per column first (its unused ``tieBreaker``);
        * per column in index order: the centre ``floor((c + 0.5) * float32(N / C))``; the
          neighbourhood in NuPIC's iteration order (wrapping: ``centre - r + k`` mod N for
          ``k < min(2r + 1, N)``; else the clipped range, ascending); ``round(size *
          float32(pct))`` of it by selection sampling; then over the pool in ascending input
          order one ``real64 <= 0.5`` (connected?) and one ``real64`` for the value:
          ``float32(thr + (1 - thr) u)`` or ``float32(thr u)``, rounded down to 1e-5 as
          ``round5_`` does (float32 product, truncation, division in double), 0 below the trim
          threshold;
        * ties of global inhibition go to the higher column index (``addToWinners_``).
        """
        cfg = self._cfg
        C, N = self._n_cols, self._n_in
        st = NupicRandom(int(seed)).state
        for _ in range(C):
            real64(st)
        if cfg.potential_radius < 0:
            radius = N
        else:
            radius = min(int(cfg.potential_radius), N)      # SpatialPooler caps it at N
        pct = np.float32(cfg.potential_pct)
        thr = np.float32(cfg.syn_perm_connected)
        span = np.float32(np.float32(1.0) - thr)
        trim = np.float32(np.float32(cfg.syn_perm_active_inc) / 2.0)
        step = np.float64(np.float32(N) / np.float32(C))
        pools, perms = [], []
        for c in range(C):
            center = int(np.floor((c + 0.5) * step))
            if cfg.wrap_around:
                hood = (center - radius + np.arange(min(2 * radius + 1, N))) % N
            else:
                hood = np.arange(max(0, center - radius), min(N - 1, center + radius) + 1)
            hood = hood.astype(np.uint32)
            n_pot = int(np.floor(np.float32(hood.size) * pct + np.float32(0.5)))  # float32
            chosen = np.empty(n_pot, np.uint32)
            sample_into(st, hood, chosen)
            pot = np.sort(chosen.astype(np.int32))
            p = np.empty(n_pot, np.float32)
            _k.sp_nupic_initial_permanences(st, thr, span, trim, p)
            pools.append(pot)
            perms.append(p)
        self._set_pool_sizes(np.array([a.size for a in pools], np.int64))
        self._pot_input = np.concatenate(pools).astype(np.int32)
        self._perm_full = np.concatenate(perms).astype(np.float32)
        self._tie_rank = np.arange(C, dtype=np.int32)

    def _build_index(self):
        """Connected flags, the input-major pool matrix and, per column, the list of
        nonzero-permanence synapses (positions in the column's input-sorted pool)."""
        C = self._n_cols
        pool = int(np.diff(self._col_start).max())
        dtype = np.int16 if pool < 16383 else np.int32
        self._posm = np.zeros((self._n_in, C), dtype)
        # connected bits (n_in rows of ceil(C / 64) words), then the overlap's bit planes and
        # two scratch rows (see _kernels.sp_overlap_planes)
        self._bits = np.zeros((self._n_in + _k.SP_PLANES + 2, (C + 63) // 64), np.uint64)
        n_syn = self._pot_input.shape[0]
        self._cinp = np.zeros(n_syn, np.int32)       # compact lists of nonzero synapses
        self._cperm = np.zeros(n_syn, np.float32)
        self._cconn = np.zeros(n_syn, np.uint8)
        self._col_nz = np.zeros(C, np.int64)
        self._conn_count = np.zeros(C, np.int64)
        if not _k.sp_build_index(self._col_start, self._pot_input, self._perm_full,
                                 self._conn_thr, self._col_nz, self._cinp, self._cperm,
                                 self._cconn, self._posm, self._bits,
                                 self._conn_count):
            raise ValueError('SP state: expected each column\'s potential inputs strictly '
                             'increasing')
        self._wspan = self._word_spans(self._input_spans())
        # column-major pool membership bits; the last row is the step's active-input mask
        self._pool_bits = np.zeros((C + 1, (self._n_in + 63) // 64), np.uint64)
        _k.sp_pool_bits(self._col_start, self._pot_input, self._pool_bits)

    def _input_spans(self):
        """Per input bit, the shortest cyclic run of columns that holds every column whose
        potential pool contains it, as (first column, length) int64 rows (the overlap reads
        only that part of the bit's pool-matrix row; pools never change)."""
        C = self._n_cols
        spans = np.zeros((2, self._n_in), np.int64)
        for i in range(self._n_in):
            cols = np.flatnonzero(self._posm[i])
            if cols.size == 0:
                continue
            gaps = np.diff(cols)
            g = int(np.argmax(gaps)) if gaps.size else 0
            if gaps.size == 0 or cols[0] + C - cols[-1] >= gaps[g]:
                spans[:, i] = cols[0], cols[-1] - cols[0] + 1
            else:                           # the run wraps from column C - 1 to column 0
                spans[:, i] = cols[g + 1], cols[g] + C - cols[g + 1] + 1
        return spans

    def _word_spans(self, spans):
        """The column spans as ranges of 64-column words of the bit matrix, (4, n_in) int64:
        (first, end) and, for a run that wraps past the last column, a second (first, end)
        from word 0; ranges that would share a word become the whole row."""
        C = self._n_cols
        nw = (C + 63) // 64
        ws = np.zeros((4, self._n_in), np.int64)
        for i in range(self._n_in):
            lo, length = int(spans[0, i]), int(spans[1, i])
            if length == 0:
                continue
            hi = lo + length                # exclusive, may pass C (wraps)
            if hi <= C:
                ws[:2, i] = lo >> 6, ((hi - 1) >> 6) + 1
            else:
                a0, b1 = lo >> 6, ((hi - C - 1) >> 6) + 1
                ws[:2, i] = (0, nw) if b1 > a0 else (a0, nw)
                if b1 <= a0:
                    ws[2:, i] = 0, b1
        return ws

    def _pack(self):
        """Pack the per-column and per-synapse arrays by row (few kernel arguments = cheap
        calls); the attribute names stay as row views."""
        C = self._n_cols
        self._coli = np.zeros((3, C + 1), np.int64)
        self._coli[0] = self._col_start
        self._coli[1, :C] = self._col_nz
        self._coli[2, :C] = self._conn_count
        self._col_start, self._col_nz, self._conn_count = self._coli
        self._colk = np.zeros((3, C), np.int32)
        self._colk[0] = self._overlaps
        self._colk[1] = self._tie_rank
        self._overlaps, self._tie_rank, self._out = self._colk
        self._colf = np.stack([self._boosted, self._bf, self._odc, self._adc, self._min_odc,
                               self._min_adc]).astype(np.float64)
        (self._boosted, self._bf, self._odc, self._adc, self._min_odc,
         self._min_adc) = self._colf
        self._syni = np.stack([self._cinp, self._pot_input]).astype(np.int32)
        self._cinp, self._pot_input = self._syni
        self._scratchf = np.stack([self._rec_val, self._vals]).astype(np.float32)
        self._rec_val, self._vals = self._scratchf

    def _canonical(self):
        """(pot_input, perm) in pool order (each column's pool in ascending input order)."""
        perm = np.empty(self._pot_input.shape[0], np.float32)
        _k.sp_full_permanences(self._col_start, self._col_nz, self._cinp, self._cperm,
                               self._posm, perm)
        return self._pot_input.copy(), perm

    # ------------------------------------------------------------------------------ helpers
    def _use_global(self):
        return self._cfg.global_inhibition or self._inh_radius > int(self._dims.max())

    def _area(self):
        return int(np.prod(np.minimum(self._dims, 2 * self._inh_radius + 1)))

    def _density(self):
        if self._cfg.local_area_density > 0:
            return float(self._cfg.local_area_density)
        return min(self._cfg.num_active_columns_per_inh_area / min(self._n_cols, self._area()),
                   0.5)

    def _k_global(self):
        if self._cfg.num_active_columns_per_inh_area > 0:
            return int(self._cfg.num_active_columns_per_inh_area)
        return int(self._cfg.local_area_density * self._n_cols)

    def _offsets(self):
        key = (self._inh_radius, self._cfg.wrap_around)
        if getattr(self, '_offsets_key', None) != key:
            self._offsets_cache = neighborhood_offsets(self._cfg.column_dimensions,
                                                       self._inh_radius, self._cfg.wrap_around)
            self._offsets_key = key
        return self._offsets_cache

    def _update_inhibition_radius(self):
        """Eq. 6: r_inh = (CS_avg * PI_col - 1) / 2, at least 1, rounded (NuPIC)."""
        if self._cfg.global_inhibition:
            self._inh_radius = int(self._dims.max())
            return
        span = _k.sp_avg_connected_span(self._col_start, self._col_nz, self._cinp, self._cconn)
        diameter = span * self._n_cols / self._n_in
        side = diameter ** (1.0 / self._dims.size) if diameter > 0 else 0.0
        radius = max(1.0, (side - 1.0) / 2.0)
        self._inh_radius = int(radius + 0.5)

    def _update_min_duty_cycles(self):
        cfg = self._cfg
        if self._use_global() and cfg.nupic_exact:          # float32, as nupic.core
            f32 = np.float32
            self._min_odc[:] = f32(f32(cfg.min_pct_overlap_duty_cycles) * f32(self._odc.max()))
            self._min_adc[:] = f32(f32(cfg.min_pct_active_duty_cycles) * f32(self._adc.max()))
        elif self._use_global():
            self._min_odc[:] = cfg.min_pct_overlap_duty_cycles * self._odc.max()
            self._min_adc[:] = cfg.min_pct_active_duty_cycles * self._adc.max()
        else:
            off = self._offsets()
            _k.sp_neighborhood_reduce(self._odc, self._dims, off, cfg.wrap_around, 0,
                                      self._min_odc)
            _k.sp_neighborhood_reduce(self._adc, self._dims, off, cfg.wrap_around, 0,
                                      self._min_adc)
            self._min_odc *= cfg.min_pct_overlap_duty_cycles
            self._min_adc *= cfg.min_pct_active_duty_cycles

    def _boost_code(self):
        cfg = self._cfg
        if cfg.boost_mode == 'linear':
            return 1
        if cfg.boost_mode == 'exponential' and cfg.boost_strength > 0:
            return 2 if cfg.global_inhibition else 3
        return 0

    def _global_target_density(self):
        cfg = self._cfg
        if cfg.local_area_density > 0:
            return float(cfg.local_area_density)
        return min(cfg.num_active_columns_per_inh_area / min(self._n_cols, self._area()), 0.5)

    def _prepare_step(self):
        """Per-step kernel parameters; they change only with the inhibition radius."""
        use_global = self._use_global()
        self._step_offsets = self._no_offsets if use_global else self._offsets()
        self._iprm = np.array([self._stim, self._k_global(), use_global, self._cfg.wrap_around,
                               self._boost_code(), self._cfg.nupic_exact], np.int64)
        period = float(min(self._cfg.duty_cycle_period, max(self._iteration, 1)))
        self._dprm = np.array([0.0 if use_global else self._density(), period,
                               self._cfg.max_boost, self._cfg.boost_strength,
                               self._global_target_density()])
        self._step_key = self._inh_radius
        self._raw_global = use_global       # the kernel skips the scores: see boosted_overlaps
        self._boosting = self._boost_code() != 0

    # ------------------------------------------------------------------------------ compute
    def compute(self, active_input, learn=True):
        """One SP step.

        Parameters
        ----------
        active_input : array of int
            Sorted unique indices (< input_size) of the active input bits (or a dense bool
            array of length input_size).
        learn : bool
            Apply eq. 5, duty cycles, boosting and the periodic updates.

        Returns
        -------
        numpy.ndarray of int32
            Sorted indices of the active columns.
        """
        # the kernel checks the order and range first (no separate call on the hot path)
        idx = as_index_array(active_input, self._n_in, 'active_input', check=False)
        if idx.shape[0] > 32767:
            index_error(_k.check_indices(idx, self._n_in), idx, self._n_in, 'active_input')
            raise ValueError('active_input: expected at most 32767 active bits')
        if self._step_key != self._inh_radius:
            self._prepare_step()
        dprm = self._dprm
        period_before = dprm[1]
        it = self._iteration
        if learn:
            it += 1
            if it <= self._cfg.duty_cycle_period:
                dprm[1] = it
        elif it < self._cfg.duty_cycle_period:
            dprm[1] = max(it, 1)
        n = _k.sp_step(idx, learn, self._iprm, self._fprm, dprm, self._dims,
                       self._step_offsets, self._coli, self._colk, self._colf, self._syni,
                       self._cperm, self._cconn, self._posm, self._bits, self._pool_bits,
                       self._wspan, self._delta, self._marks, self._rec_inp, self._scratchf)
        if n < 0:
            dprm[1] = period_before
            index_error(-n, idx, self._n_in, 'active_input')
        self._iteration = it
        active = self._out[:n].copy()
        self._boosted_valid = not (self._raw_global and not (learn and self._boosting))
        # unboosted global inhibition leaves the counts in the bit planes
        self._overlaps_valid = self._boosted_valid
        self._planes_used = int(idx.shape[0]).bit_length()
        if learn and self._iteration % self._cfg.update_period == 0:
            self._update_inhibition_radius()
            self._update_min_duty_cycles()
        self._active = active
        return active

    # --------------------------------------------------------------------------- inspection
    config = Attribute('_cfg', 'The SpatialPoolerConfig.')
    num_columns = Attribute('_n_cols', 'Number of columns.')

    @property
    def active_columns(self):
        """Sorted int32 indices of the last step's active columns (read-only)."""
        return read_only(self._active)

    @property
    def overlaps(self):
        """Last step's overlap per column (connected synapses on active bits), int32."""
        if not self._overlaps_valid:
            _k.sp_unpack_overlaps(self._bits, self._n_in, self._planes_used, self._overlaps)
            self._overlaps_valid = True
        return read_only(self._overlaps)

    @property
    def boosted_overlaps(self):
        """Last step's eq. 3 score per column (0 below the minimum overlap), float64."""
        if not self._boosted_valid:     # unboosted global steps skip it in the kernel
            o = self.overlaps
            self._boosted[:] = np.where((o > 0) & (o >= self._stim), o, 0)
            self._boosted_valid = True
        return read_only(self._boosted)

    boost_factors = ArrayView('_bf', 'Boost factor per column (float, read-only).')
    active_duty_cycles = ArrayView('_adc', 'Active duty cycle per column (a share of steps).')
    overlap_duty_cycles = ArrayView('_odc', 'Overlap duty cycle per column (a share of steps).')
    min_active_duty_cycles = ArrayView('_min_adc', 'Minimum active duty cycle per column.')
    min_overlap_duty_cycles = ArrayView('_min_odc', 'Minimum overlap duty cycle per column.')

    inhibition_radius = Attribute('_inh_radius', 'Inhibition radius, columns.')
    iteration = Attribute('_iteration', 'Number of learning steps so far (inference steps do '
                          'not count).')

    def permanences(self, column):
        """(potential input indices int32, permanences float32) of one column (copies)."""
        if not 0 <= int(column) < self._n_cols:
            raise ValueError(f'column: expected an index in [0, {self._n_cols}), got {column}')
        a, b = self._col_start[column], self._col_start[column + 1]
        vals = np.zeros(b - a, np.float32)
        _k.sp_column_values(int(column), self._col_start, self._col_nz, self._cinp, self._cperm,
                            self._posm, vals)
        return self._pot_input[a:b].copy(), vals

    def connected_counts(self):
        """Connected synapses per column, int64."""
        return self._conn_count[:self._n_cols].copy()

    # -------------------------------------------------------------------------- persistence
    def get_state(self):
        """Every array needed to continue bit-identically (no objects, no pickle)."""
        st = self._rng.bit_generator.state
        if st['bit_generator'] != 'PCG64':
            raise ValueError('expected a PCG64 generator')
        words = []
        for v in (st['state']['state'], st['state']['inc']):
            words += [v >> 64, v & _MASK64]
        self.boosted_overlaps           # noqa: B018 (fills the lazily derived scores)
        pot_input, perm = self._canonical()
        return {
            'col_start': self._col_start.copy(),
            'pot_input': pot_input,
            'perm': perm,
            'tie_rank': self._tie_rank.copy(),
            'overlap_duty_cycles': self._odc.copy(),
            'active_duty_cycles': self._adc.copy(),
            'min_overlap_duty_cycles': self._min_odc.copy(),
            'min_active_duty_cycles': self._min_adc.copy(),
            'boost_factors': self._bf.copy(),
            'overlaps': self.overlaps.copy(),
            'boosted_overlaps': self._boosted.copy(),
            'active_columns': self._active.copy(),
            'scalars': np.array([self._iteration, self._inh_radius], np.int64),
            'rng_words': np.array(words, np.uint64),
            'rng_extra': np.array([st['has_uint32'], st['uinteger']], np.uint64),
        }

    @classmethod
    def from_state(cls, config, state):
        """Rebuild a SpatialPooler from ``get_state()`` output and its config."""
        return cls(config, _state=state)

    def _load(self, state):
        C = self._n_cols
        need = {'col_start': (C + 1,), 'tie_rank': (C,), 'overlap_duty_cycles': (C,),
                'active_duty_cycles': (C,), 'min_overlap_duty_cycles': (C,),
                'min_active_duty_cycles': (C,), 'boost_factors': (C,), 'overlaps': (C,),
                'boosted_overlaps': (C,), 'scalars': (2,), 'rng_words': (4,),
                'rng_extra': (2,)}
        for key, shape in need.items():
            if key not in state:
                raise ValueError(f'SP state: expected key {key!r}')
            if np.shape(state[key]) != shape:
                raise ValueError(f'SP state: expected {key} of shape {shape} for this config, '
                                 f'got {np.shape(state[key])}')
        for key in ('pot_input', 'perm', 'active_columns'):
            if key not in state:
                raise ValueError(f'SP state: expected key {key!r}')
        self._col_start = np.array(state['col_start'], np.int64)
        self._pot_input = np.array(state['pot_input'], np.int32)
        self._perm_full = np.array(state['perm'], np.float32)
        n_syn = int(self._col_start[-1])
        if self._pot_input.shape != (n_syn,) or self._perm_full.shape != (n_syn,):
            raise ValueError(f'SP state: expected {n_syn} potential synapses')
        if n_syn and (self._pot_input.min() < 0 or self._pot_input.max() >= self._n_in):
            raise ValueError(f'SP state: expected potential inputs < {self._n_in}')
        self._tie_rank = np.array(state['tie_rank'], np.int32)
        self._odc = np.array(state['overlap_duty_cycles'], np.float64)
        self._adc = np.array(state['active_duty_cycles'], np.float64)
        self._min_odc = np.array(state['min_overlap_duty_cycles'], np.float64)
        self._min_adc = np.array(state['min_active_duty_cycles'], np.float64)
        self._bf = np.array(state['boost_factors'], np.float64)
        self._overlaps = np.array(state['overlaps'], np.int32)
        self._boosted = np.array(state['boosted_overlaps'], np.float64)
        self._active = np.array(state['active_columns'], np.int32)
        self._iteration, self._inh_radius = (int(v) for v in state['scalars'])
        w = [int(v) for v in state['rng_words']]
        extra = [int(v) for v in state['rng_extra']]
        bitgen = np.random.PCG64()
        bitgen.state = {'bit_generator': 'PCG64',
                        'state': {'state': (w[0] << 64) | w[1], 'inc': (w[2] << 64) | w[3]},
                        'has_uint32': extra[0], 'uinteger': extra[1]}
        self._rng = np.random.Generator(bitgen)
        self._build_index()
        del self._perm_full
