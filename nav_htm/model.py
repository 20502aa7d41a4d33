"""Nav-HTM: the pure (ROS-free) learning-from-demonstration model of Zhang et al. 2018.

Zhang et al. (2018), Results: every sampling time (1 Hz) the image category, the minimum depth of
the central ROI and the motion (translational and rotational speed) are encoded into the 1024-bit
SDR of eq. (13) (:class:`nav_htm.encoding.NavEncoder`); an SP + TM with Table 1's parameters
(:func:`htm_core.params.nav_htm`) learns the sequence of a demonstration and predicts the
motion one sampling time ahead ("the Nav-HTM outputs the predicted inputs at t_i+1; the
motion commands can be split from these predictions").

API (used by ``nav_htm.nav_htm_encoder_node`` / ``nav_htm.nav_htm_node`` / ``nav_htm_online``)::

    model = NavHTM(NavHTMConfig(), seed=0)
    model.train(samples, passes=6)        # samples: (category, min_depth_m, v_mps, w_radps)
    model.reset()                          # start of a sequence (a route)
    p = model.step(category, depth_image_or_min_depth_m, v_mps, w_radps)   # learn=False
    p.v_mps, p.w_radps                     # the predicted NEXT command
    p.likelihood, p.retrieved              # anomaly guard of the INPUT action (see below)
    model.save('model_dir'); model = NavHTM.load('model_dir')

Inputs of a step: the motion fields carry the command in force at that sampling time (the
demonstrator's ``/cmd_vel`` when training and offline; in closed loop the action predicted at
the previous step, fed back, as in the Nav-HTM paper's online experiment).

Anomaly-guarded action retrieval (Zhang et al. 2018, Discussion "Anomaly detection").
Reading: the likelihood of a *predicted action* is NuPIC's anomaly likelihood of the record
made of the next perception and that action once it is fed back as the next input, i.e. how
well the model predicted that action: the anomaly (``NavHTMConfig.guard_rule``) is the smaller
of the TM's (the share of the active columns of the speed fields that the TM did not predict)
and the predictors' surprise at the action.  In :meth:`NavHTM.step`, before the record is
committed, that anomaly is computed on trial (SP without learning; nothing changes), and its
likelihood is evaluated on trial too (``AnomalyLikelihood.peek``: the state is left as it
was).  Above ``likelihood_threshold`` (P_th = 0.90) the fed-back action is replaced by the
remembered demonstration action, retrieved from a memory of the demonstration's
(record at t-1 -> command in force at t) pairs by the best overlap with the record fed at the
previous step (ties: the entry nearest the present position along the route), and the
replaced record is what the TM sees.  The likelihood history always receives
the anomaly of the committed record, so one replaced impulse does not keep the moving
average high.  The likelihood's distribution is fitted on a calibration pass over the
demonstration after training (no learning), so a 140-sample demonstration needs no 388-record
probation (NuPIC's defaults).

Persistence: a model directory holds ``nav_htm.json`` (manifest) naming ``htm-<token>.npz``
(:meth:`htm_core.HTMModel.save`) and ``nav-<token>.npz`` (memory, likelihood, config;
:func:`htm_core.persistence.save_state`).  The files are written first, the manifest is
replaced atomically last, then the old files are deleted: a crash leaves the old model or the
new one.  No pickle.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass, field, fields
import json
import math
import os
from pathlib import Path
import secrets
import time
from typing import Sequence

import numpy as np
from numba import njit

from htm_core.anomaly_likelihood import (AnomalyLikelihood, AnomalyLikelihoodConfig,
                                         log_likelihood)
from htm_core.params import nav_htm as nav_htm_params
from htm_core.persistence import load_state, save_state

from sensorimotor_common.atomic import atomic_open, read_manifest
from sensorimotor_common.rgbd import BearingParams

from .encoding import NavEncoder, NavEncodingConfig

_BEARING_FIELDS = {f.name for f in fields(BearingParams)}

__all__ = ['NavHTMConfig', 'NavPrediction', 'NavHTM', 'TrainReport', 'MODEL_KIND',
           'MODEL_VERSION', 'MANIFEST', 'load_config']

MODEL_KIND = 'nav_htm.NavHTM'
MODEL_VERSION = 1
MANIFEST = 'nav_htm.json'

_M_TO_CM = 100.0
_RAD_TO_DEG = 180.0 / math.pi


@njit(cache=True, nogil=True)
def unpredicted_share(cols, predictive_cells, cells_per_column, field_mask, use_mask, scratch):
    """Share of the active columns ``cols`` that hold none of ``predictive_cells`` (the TM's
    prediction made at the previous step), counting only the columns of ``field_mask`` when
    ``use_mask`` and at least one active column lies in it; 0.0 without active columns.

    ``cols``: (k,) int column indices; ``predictive_cells``: (m,) int cell indices;
    ``field_mask``: (columns,) bool; ``scratch``: (columns,) bool, all False (left so).
    """
    for j in range(predictive_cells.shape[0]):
        scratch[predictive_cells[j] // cells_per_column] = True
    restrict = False
    if use_mask:
        for j in range(cols.shape[0]):
            if field_mask[cols[j]]:
                restrict = True
                break
    total = 0
    hit = 0
    for j in range(cols.shape[0]):
        c = cols[j]
        if restrict and not field_mask[c]:
            continue
        total += 1
        if scratch[c]:
            hit += 1
    for j in range(predictive_cells.shape[0]):
        scratch[predictive_cells[j] // cells_per_column] = False
    if total == 0:
        return 0.0
    return 1.0 - hit / total


def unpredicted_share_reference(cols, predicted_columns, field_mask) -> float:
    """Plain numpy version of :func:`unpredicted_share` (for the tests), from the predicted
    columns; ``field_mask`` None counts every active column."""
    cols = np.asarray(cols)
    if field_mask is not None:
        inside = field_mask[cols]
        if inside.any():
            cols = cols[inside]
    if cols.size == 0:
        return 0.0
    hit = np.count_nonzero(np.isin(cols, np.asarray(predicted_columns)))
    return 1.0 - hit / cols.size


def _default_likelihood() -> AnomalyLikelihoodConfig:
    # No learning period (the calibration pass runs on a trained model), 100 estimation
    # records (less than one 140-sample demonstration), re-estimation every 100 records; only
    # unusually HIGH scores count (params.nav_htm).  Averaging window 1, not NuPIC's 10: the
    # guard judges one action, and a 10-record average dilutes a single-step impulse to a
    # tenth (measured: likelihood 0.48 for the impulse of the Nav-HTM paper's test at 10, 0.99 at
    # 1); with 10 every replaced action also keeps the average high for 10 more records.
    return AnomalyLikelihoodConfig(learning_period=0, estimation_samples=100,
                                   historic_window_size=8640, reestimation_period=100,
                                   averaging_window=1, upper_tail_only=True)


@dataclass(frozen=True)
class NavHTMConfig:
    """Parameters of :class:`NavHTM`.

    encoding : NavEncodingConfig
        Eq. (13) layout (defaults: the Nav-HTM paper's fields plus the range field in the reserved
        bits; ``nav_htm.encoding.PAPER_LAYOUT`` for the paper-literal layout).
    likelihood : AnomalyLikelihoodConfig
        Likelihood of the input records (see module doc).
    likelihood_threshold : float
        P_th of the Nav-HTM paper's action retrieval (0.90).
    guard : bool
        Apply the anomaly-guarded retrieval in :meth:`NavHTM.step` when not learning.
    local_inhibition : bool
        ``htm_core.params.nav_htm(local_inhibition=...)`` (default global, NuPIC's OPF).
    predictor_alpha : float
        Learning rate of the next-command predictors (0.02; see ``predictor_passes``).
        NuPIC's 0.1 assumes about 40 active cells (one per active column); over a
        demonstration's long runs of one input the TM keeps several predicted cells per
        column (300-400 active cells), and at 0.1 a single update saturates the softmax, so
        the last transition seen overwrites the others (measured on a synthetic 140-sample
        route: 56 % exact next commands at 0.1, 95-96 % at 0.002-0.005; the misses are
        command switches).  On the corridor bags the TM's active cells at a command switch
        are 95 % those of the steps around it, and a switch (one step per pass) needs many
        predictor updates: 0.02 with ``predictor_passes`` learns every switch of the training
        demonstration (0.002 with 6 passes: 5 of 18, and the closed loop drove past the
        closed door).
    predictor_passes : int
        Passes after the HTM passes in which only the predictors learn, on the frozen SP and
        TM (24).  The frozen TM gives the same active cells every pass, so they are computed
        once and the predictors replay them (cheap: about 10 ms a pass); training stops early
        when every next command of the demonstration is predicted.
    htm_passes : int
        Training passes in which SP and TM learn (default: all); later passes would train
        only the predictors on the frozen representation (measured: no better).
    readout : {'classifier', 'columns'}
        How the next command is split from the prediction.  ``'classifier'`` (default): the
        NuPIC SDR classifier (one-step predictors) on the TM's active cells.  ``'columns'``
        (the Nav-HTM paper's wording: "the Nav-HTM outputs the predicted inputs at t_i+1; the
        motion
        commands can be split from these predictions"): the TM's predicted columns are mapped
        back onto the input bits through the SP's connected synapses and the motion fields
        decoded.  Measured (demonstrations 1-3, model trained on 1): offline exact next
        commands 0.85 / 0.76 / 0.81 (classifier) vs 0.91 / 0.80 / 0.85 (columns), but in a
        closed-loop replay 0.78 / 0.74 / 0.76 vs 0.02-0.06: after a reset the predicted
        columns are a union of every learned continuation, and the wrong one fed back locks
        the loop into it.
    predictor_input : {'active_columns', 'tm_cells', 'tm_cells_and_columns'}
        What the next-command predictors read: the SP's active columns (``'active_columns'``,
        default: the present record only; Zhang et al. 2018, "lateral connections between
        cells will typically be turned off in sensorimotor inference"), the TM's active cells
        (``'tm_cells'``: the command in the context of the sequence so far) or both
        (``'tm_cells_and_columns'``: the active cells and the first cell of every active
        column).  The demonstrator's every command is a function of the present perception and
        the command in force, which is what one record holds; the TM's cells add the
        demonstration's timing, which a varied world does not keep: in closed loop with the
        cells the robot slowed, stopped or turned where the demonstration had after so many
        periods (a stop at 0.69 m, the third period after the slow-down), and a column that
        bursts on a record met off that timing makes all its 32 cells vote for every learned
        continuation (a turn at 0.60 m from the chair).  Measured on tuning seeds (default
        1001-1010, start 2001-2010, layout 3001-3010; routes completed of 10) with the
        31-bit bearing: ``'tm_cells_and_columns'`` 4 default, ``'active_columns'`` 9 / 9 / 7.
        (Before the perception fields, with the range and the bearing narrower, the columns
        alone completed no route: a stopped record was followed by both a stop and a turn.)
    anomaly_fields : tuple of str
        Fields whose columns the guard's raw anomaly counts (('tran', 'rot'): the anomaly of
        the *action*, the Nav-HTM paper's "anomaly likelihood for each predicted action"); a column
        belongs to a field when most of its connected synapses lie in it.  Empty: every
        active column.  Measured on demonstration 1 replayed in closed loop:
        with every column, the perception the TM cannot time (the 18 identical far records through
        the open door, the view during the turns) puts 17 clean actions above P_th and the
        impulse of 15 cm/s at 0.82; with the action columns 10 and 0.84: the TM itself still
        mispredicts some actions after its passes (see ``guard_rule``).
        Used when not learning (the SP's connections are then fixed and cached).
    guard_rule : {'tm_and_predictor', 'tm'}
        ``'tm'``: the guard's anomaly is the TM's (over ``anomaly_fields``).
        ``'tm_and_predictor'`` (default): the smaller of that and the predictors' surprise
        at the action, 1 - min over both speeds of P(action bucket) / P(most probable
        bucket) under the previous step's prediction: an action is anomalous only when
        neither the TM nor the next-command predictors expected it.  Measured on
        demonstration 1 replayed in closed loop: with ``'tm'`` 10 clean actions above P_th
        (where the TM itself lost the sequence but the predictors did not) and the impulse at
        0.84; with the rule none, and the impulse at 1.0 (replaced).  In a clean closed loop
        the fed-back action is the predictors' own choice, so the rule cannot fire there: it
        fires when an action that the predictors did not choose reaches the model (the
        paper's impulse) and the TM did not expect it either.
    sp_seed, tm_seed : int or None
        Seeds of SP and TM; None = derived from the model seed.
    """

    encoding: NavEncodingConfig = field(default_factory=NavEncodingConfig)
    likelihood: AnomalyLikelihoodConfig = field(default_factory=_default_likelihood)
    likelihood_threshold: float = 0.90
    guard: bool = True
    local_inhibition: bool = False
    predictor_alpha: float = 0.02
    htm_passes: int = 100
    predictor_passes: int = 24
    readout: str = 'classifier'
    predictor_input: str = 'active_columns'
    anomaly_fields: tuple = ('tran', 'rot')
    guard_rule: str = 'tm_and_predictor'
    sp_seed: int = None
    tm_seed: int = None

    def __post_init__(self):
        if not isinstance(self.encoding, NavEncodingConfig):
            raise ValueError('encoding must be a NavEncodingConfig')
        if not isinstance(self.likelihood, AnomalyLikelihoodConfig):
            raise ValueError('likelihood must be an AnomalyLikelihoodConfig')
        t = self.likelihood_threshold
        if not (isinstance(t, (int, float)) and 0.0 < float(t) < 1.0):
            raise ValueError(f'likelihood_threshold must be in (0, 1), got {t!r}')
        if self.guard_rule not in ('tm_and_predictor', 'tm'):
            raise ValueError(f"guard_rule must be 'tm_and_predictor' or 'tm', got "
                             f'{self.guard_rule!r}')
        if self.readout not in ('columns', 'classifier'):
            raise ValueError(f"readout must be 'columns' or 'classifier', got {self.readout!r}")
        if self.predictor_input not in ('active_columns', 'tm_cells', 'tm_cells_and_columns'):
            raise ValueError(f"predictor_input must be 'active_columns' or 'tm_cells', got "
                             f"{self.predictor_input!r}")
        a = self.predictor_alpha
        if not (isinstance(a, (int, float)) and math.isfinite(a) and a > 0):
            raise ValueError(f'predictor_alpha must be > 0, got {a!r}')
        object.__setattr__(self, 'anomaly_fields', tuple(str(f) for f in self.anomaly_fields))
        n = self.predictor_passes
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 0:
            raise ValueError(f'predictor_passes must be an int >= 0, got {n!r}')

    def to_json(self) -> dict:
        return {'encoding': self.encoding.to_dict(), 'likelihood': asdict(self.likelihood),
                'likelihood_threshold': float(self.likelihood_threshold),
                'guard': bool(self.guard), 'local_inhibition': bool(self.local_inhibition),
                'predictor_alpha': float(self.predictor_alpha),
                'htm_passes': int(self.htm_passes),
                'predictor_passes': int(self.predictor_passes), 'readout': self.readout,
                'predictor_input': self.predictor_input,
                'anomaly_fields': list(self.anomaly_fields), 'guard_rule': self.guard_rule,
                'sp_seed': self.sp_seed,
                'tm_seed': self.tm_seed}

    @classmethod
    def from_json(cls, d: dict) -> 'NavHTMConfig':
        try:
            enc = {k: tuple(v) if isinstance(v, list) else v for k, v in d['encoding'].items()}
            # models saved before the near echo had its own threshold read near at the bit's
            enc.setdefault('near_echo_threshold', enc.get('depth_threshold', 0.40))
            # models saved with the bearing parameters as flat ``bearing_*`` fields
            flat = {k[len('bearing_'):]: enc.pop(k) for k in list(enc)
                    if k.startswith('bearing_') and k[len('bearing_'):] in _BEARING_FIELDS}
            if flat:
                enc['bearing'] = {**enc.get('bearing', {}), **flat}
            return cls(encoding=NavEncodingConfig(**enc),
                       likelihood=AnomalyLikelihoodConfig(**d['likelihood']),
                       likelihood_threshold=float(d['likelihood_threshold']),
                       guard=bool(d['guard']), local_inhibition=bool(d['local_inhibition']),
                       predictor_alpha=float(d['predictor_alpha']),
                       htm_passes=int(d['htm_passes']),
                       predictor_passes=int(d.get('predictor_passes', 0)),
                       anomaly_fields=tuple(d.get('anomaly_fields', ())),
                       guard_rule=str(d.get('guard_rule', 'tm')),
                       readout=str(d['readout']),
                       predictor_input=str(d.get('predictor_input', 'tm_cells')),
                       sp_seed=d['sp_seed'],
                       tm_seed=d['tm_seed'])
        except (KeyError, TypeError, AttributeError) as exc:
            raise ValueError(f'bad NavHTMConfig: {exc!r}') from None


@dataclass(frozen=True)
class NavPrediction:
    """Output of one :meth:`NavHTM.step`.

    v_mps, w_radps : float
        The predicted NEXT command (m/s, rad/s); NaN before anything was learned.
    raw_anomaly : float
        TM raw anomaly of the committed record (fraction of active columns not predicted).
    likelihood, log_likelihood : float
        Anomaly likelihood of the input record as it came in (the fed-back action with the
        present perception), evaluated before the guard acted; 0.5 in probation.
    retrieved : bool
        The input action was replaced by the remembered demonstration action.
    retrieved_from : int or None
        Index (sample number of the demonstration) of the memory entry used.
    input_v_mps, input_w_radps : float
        The action the TM actually received (the remembered one when ``retrieved``).
    candidate_raw_anomaly : float
        Trial anomaly of the input record before the guard, over the columns of
        ``config.anomaly_fields`` (NaN when not evaluated).
    v_probability, w_probability : float
        Predictor probability of the predicted buckets.
    step : int
        Records since the last :meth:`NavHTM.reset` (0 = first).
    """

    v_mps: float
    w_radps: float
    raw_anomaly: float
    likelihood: float
    log_likelihood: float
    retrieved: bool = False
    retrieved_from: int = None
    input_v_mps: float = math.nan
    input_w_radps: float = math.nan
    candidate_raw_anomaly: float = math.nan
    v_probability: float = math.nan
    w_probability: float = math.nan
    step: int = 0


@dataclass(frozen=True)
class TrainReport:
    """What :meth:`NavHTM.train` did: passes run, exact next-command share after each pass
    (evaluated without learning), samples, wall time in s (training + calibration)."""

    passes: int
    exact_after_pass: tuple
    samples: int
    seconds: float


def _as_records(samples) -> list:
    """(category, min_depth m, v m/s, w rad/s, bearing deg) tuples from 4- or 5-tuples (no
    bearing: NaN, none in view) or a dataset object."""
    if hasattr(samples, 'records') and callable(samples.records):
        samples = samples.records()
    out = []
    for i, s in enumerate(samples):
        try:
            if len(s) == 5:
                cat, depth, v, w, bearing = s
            else:
                (cat, depth, v, w), bearing = s, math.nan
        except (TypeError, ValueError):
            raise ValueError(f'sample {i}: expected (category, depth, v_mps, w_radps[, '
                             f'bearing_deg]), got {s!r}') from None
        out.append((cat, depth, v, w, bearing))
    return out


class NavHTM:
    """Encoder (eq. 13) -> SP -> TM -> next-command predictors, with the anomaly guard.

    Parameters
    ----------
    config : NavHTMConfig, optional
    seed : int
        Seeds SP and TM (``sp_seed = 1956 + seed``, ``tm_seed = 1960 + seed`` unless the
        config gives them).
    """

    def __init__(self, config: NavHTMConfig | None = None, seed: int = 0, _htm=None):
        from htm_core.pipeline import HTMModel, HTMModelConfig
        self.config = NavHTMConfig() if config is None else config
        if not isinstance(self.config, NavHTMConfig):
            raise ValueError(f'config must be a NavHTMConfig, got {type(config).__name__}')
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
            raise ValueError(f'seed must be an int, got {seed!r}')
        self.seed = int(seed)
        self.encoder = NavEncoder(self.config.encoding)
        if _htm is not None:
            self.htm = _htm
        else:
            params = nav_htm_params(local_inhibition=self.config.local_inhibition)
            base = params.model_config()
            pred = type(base.predictor)(steps=(1,), alpha=float(self.config.predictor_alpha),
                                        act_value_alpha=base.predictor.act_value_alpha,
                                        num_inputs=base.predictor.num_inputs)
            cfg = self.config
            htm_cfg = HTMModelConfig(
                encoder=self.encoder.encoder_config(), sp=base.sp, tm=base.tm, predictor=pred,
                predicted_field=('tran', 'rot'), likelihood=None,
                sp_seed=cfg.sp_seed if cfg.sp_seed is not None else 1956 + self.seed,
                tm_seed=cfg.tm_seed if cfg.tm_seed is not None else 1960 + self.seed)
            self.htm = HTMModel(htm_cfg)
        self.likelihood = AnomalyLikelihood(self.config.likelihood)
        n = self.encoder.width
        self.memory_keys = np.zeros((0, n), dtype=np.uint8)   # (M, n) records t-1, dense
        self.memory_actions = np.zeros((0, 2))                # (M, 2) command in force at t
        self.memory_index = np.zeros(0, dtype=np.int64)       # (M,) sample number t
        self.trained_samples = 0
        self._step = 0
        self._prev_action = None
        self._prev_bits = None
        self._prev_probs = None
        self._conn, self._conn_key = None, None
        self._trial_buckets = None    # (record, its buckets) of the last _trial_anomaly
        n_cols = self.htm.sp.num_columns
        self._guard_scratch = np.zeros(n_cols, dtype=np.bool_)   # all False between calls
        self._no_field_mask = np.zeros(n_cols, dtype=np.bool_)   # (unused when no mask)

    # ---- helpers ----------------------------------------------------------------------------
    @property
    def trained(self) -> bool:
        return self.trained_samples > 0

    def encode(self, category, depth, v_mps, w_radps, bearing_deg=math.nan) -> np.ndarray:
        """Active bits of one sample (eq. 13; see :meth:`NavEncoder.encode`)."""
        return self.encoder.encode(category, depth, v_mps, w_radps, bearing_deg)

    def _record(self, category, depth, v_mps, w_radps, bearing_deg=math.nan) -> dict:
        return self.encoder.record(category, depth, v_mps, w_radps, bearing_deg)

    def _trial_anomaly(self, bits: np.ndarray, record: dict) -> tuple:
        """(guard anomaly, active columns) the record (``bits``, ``record``) would get now
        (SP without learning; nothing changes: :meth:`_compute` can take both as they are
        when the record is committed unchanged)."""
        sp = self.htm.sp
        saved = sp._active
        cols = sp.compute(bits, learn=False)
        sp._active = saved
        buckets = self._record_buckets(record)
        self._trial_buckets = (record, buckets)    # _compute reuses them for this record
        return self._combined(self._guard_anomaly(cols, False),
                              buckets, self._prev_probs), cols

    def _record_buckets(self, record: dict) -> dict:
        h = self.htm
        return {name: h._value_encoders[name].bucket_index(record[name]) for name in h.predictors}

    def _combined(self, tm_anomaly: float, buckets: dict, probs: dict | None) -> float:
        """The guard anomaly of ``config.guard_rule`` from the TM's and the predictors'
        (``probs``: each field's bucket probabilities predicted at the previous step)."""
        if self.config.guard_rule == 'tm' or probs is None:
            return tm_anomaly
        ratios = []
        for name, b in buckets.items():
            p = probs.get(name)
            if p is None or p.size == 0:
                return tm_anomaly
            top = float(p.max())
            if not top > 0:
                return tm_anomaly
            ratios.append(float(p[b]) / top if 0 <= b < p.size else 0.0)
        return min(tm_anomaly, 1.0 - min(ratios))

    def _field_columns(self) -> np.ndarray | None:
        """(columns,) bool: the columns of ``config.anomaly_fields`` (most connected synapses
        in them); None when every column counts.  Cached while the SP does not learn."""
        if not self.config.anomaly_fields:
            return None
        key = self.htm.sp.iteration
        if getattr(self, '_fcols_key', None) != key:
            conn = self._connections()
            inside = np.zeros(self.encoder.width, dtype=np.float32)
            for name in self.config.anomaly_fields:
                inside[self.encoder.multi.field_slice(name)] = 1.0
            self._fcols = (conn @ inside) > 0.5 * np.maximum(conn.sum(axis=1), 1.0)
            self._fcols_key = key
        return self._fcols

    def _guard_anomaly(self, cols, learn: bool) -> float:
        """Share of the active columns ``cols`` (only those of ``anomaly_fields`` when not
        learning) that the TM's present prediction (its predictive cells) did not predict
        (:func:`unpredicted_share`)."""
        mask = None if learn else self._field_columns()
        return float(unpredicted_share(
            np.asarray(cols), np.asarray(self.htm.tm.predictive_cells),
            self.htm.config.tm.cells_per_column,
            self._no_field_mask if mask is None else mask, mask is not None,
            self._guard_scratch))

    def _peek_likelihood(self, raw: float) -> float:
        return float(self.likelihood.peek(raw))

    def retrieve(self, prev_bits) -> tuple:
        """(memory index, (v m/s, w rad/s)) of the remembered demonstration action that
        followed the record ``prev_bits`` (the input fed at the previous step); (None, None)
        without a memory or a previous record.  Best overlap (eq. 1) with the stored records;
        ties go to the entry nearest the present step since the last reset."""
        if self.memory_keys.shape[0] == 0 or prev_bits is None:
            return None, None
        key = np.zeros(self.encoder.width, dtype=np.int32)
        key[np.asarray(prev_bits, dtype=np.int64)] = 1
        overlap = self.memory_keys.astype(np.int32) @ key
        best = np.flatnonzero(overlap == overlap.max())
        j = int(best[np.argmin(np.abs(self.memory_index[best] - self._step))])
        v, w = self.memory_actions[j]
        return j, (float(v), float(w))

    def _compute(self, record: dict, learn: bool, bits=None, trial=None) -> tuple:
        """SP -> TM -> next-command predictors for one record; (raw anomaly, predictions), as
        :meth:`htm_core.HTMModel.compute` without its likelihood stage (this model keeps its
        own); ``self._last_guard_anomaly`` keeps :meth:`_guard_anomaly` of the record.
        ``trial``: (active columns, guard anomaly) of :meth:`_trial_anomaly` on these very
        ``bits`` (inference only): a second SP step without learning would give the same."""
        h = self.htm
        if trial is not None and not learn:
            cols, self._last_guard_anomaly = trial
            h.sp._active = cols
        else:
            cols = h.sp.compute(h.encoder.encode(record) if bits is None else bits,
                                learn=learn)
            if not learn:
                self._last_guard_anomaly = self._combined(
                    self._guard_anomaly(cols, False),
                    self._record_buckets(record), self._prev_probs)
        h.tm.compute(cols, learn=learn)
        raw = float(h.tm.anomaly)
        if learn:
            self._last_guard_anomaly = raw
        cells = self._predictor_cells(cols)
        trial_buckets, self._trial_buckets = self._trial_buckets, None
        buckets = (trial_buckets[1] if trial_buckets is not None and trial_buckets[0] is record
                   else self._record_buckets(record))
        out = {}
        for name, pred in h.predictors.items():
            out[name] = pred.compute(cells, bucket_index=buckets[name],
                                     actual_value=float(record[name]), learn=learn,
                                     infer=True)
        return raw, out

    def _predictor_cells(self, cols) -> np.ndarray:
        """Sorted int32 inputs of the next-command predictors (``config.predictor_input``):
        the TM's active cells (``'tm_cells'``), or one input per active SP column, the
        column's first cell index (``'active_columns'``)."""
        if self.config.predictor_input == 'active_columns':
            return np.sort(np.asarray(cols, dtype=np.int32)) * np.int32(
                self.htm.config.tm.cells_per_column)
        if self.config.predictor_input == 'tm_cells_and_columns':
            first = np.asarray(cols, dtype=np.int32) * np.int32(
                self.htm.config.tm.cells_per_column)
            return np.union1d(np.asarray(self.htm.tm.active_cells, dtype=np.int32),
                              first).astype(np.int32)
        return np.asarray(self.htm.tm.active_cells, dtype=np.int32)

    def _connections(self) -> np.ndarray:
        """(columns, input bits) float32 0/1 connected proximal synapses (cached while the SP
        does not learn)."""
        sp = self.htm.sp
        key = sp.iteration
        if self._conn is None or self._conn_key != key:
            conn = np.zeros((sp.num_columns, self.encoder.width), dtype=np.float32)
            thr = self.htm.config.sp.syn_perm_connected
            for c in range(sp.num_columns):
                inp, perm = sp.permanences(c)
                conn[c, inp[perm >= thr]] = 1.0
            self._conn, self._conn_key = conn, key
        return self._conn

    def _column_readout(self):
        """(v m/s, w rad/s) read from the TM's predicted columns (None if none or no motion
        run): each input bit scores the predicted columns connected to it, the motion fields
        are decoded by :meth:`NavEncoder.decode_motion` (best run), and each decoded bucket is
        mapped to the mean demonstrated value of that bucket (the predictors' actual values)
        when it has one."""
        cols = self.htm.tm.predicted_columns
        if cols.size == 0:
            return None
        scores = self._connections()[cols].sum(axis=0).astype(np.float64)
        md = self.encoder.decode_motion(scores)
        if not (math.isfinite(md.v) and math.isfinite(md.w)):
            return None
        out = []
        for name, x, scale in (('tran', md.v, _M_TO_CM), ('rot', md.w, _RAD_TO_DEG)):
            b = self.encoder.multi.field(name).bucket_index(x * scale)
            actual = self.htm.predictors[name].actual_values
            if b < actual.size and math.isfinite(actual[b]):
                x = float(actual[b]) / scale
            out.append(float(x))
        return tuple(out)

    # ---- stepping ---------------------------------------------------------------------------
    def reset(self) -> None:
        """Start of a new sequence (route): TM and predictor histories are cleared; learned
        connections, memory and the likelihood's history stay."""
        self.htm.reset()
        self._step = 0
        self._prev_action = None
        self._prev_bits = None
        self._prev_probs = None

    def step(self, category, depth_or_min_depth, v_mps: float, w_radps: float,
             bearing_deg: float = math.nan, learn: bool = False,
             guard: bool | None = None) -> NavPrediction:
        """One sampling time: encode, (guard), SP, TM, predict the next command.

        Parameters
        ----------
        category : int or str
            Image category (number or label of ``config.encoding.categories``).
        depth_or_min_depth : ndarray (H, W) or float
            Depth image (float m / uint16 mm) or the ROI minimum in m (NaN = missing).
        v_mps, w_radps : float
            The command in force now (demonstration) or the action fed back (closed loop).
        bearing_deg : float, optional
            Landmark bearing in deg, left positive
            (:func:`sensorimotor_common.rgbd.landmark_bearing`); NaN = none in view.  Read only
            by the bearing field of the encoding.
        learn : bool
            Learn SP, TM and predictors from this record (the guard is then off).
        guard : bool, optional
            Anomaly-guarded retrieval (default ``config.guard``; never while learning).

        Returns
        -------
        NavPrediction
        """
        guard = self.config.guard if guard is None else bool(guard)
        guard = guard and not learn
        enc = self.encoder.encode_detailed(category, depth_or_min_depth, v_mps, w_radps,
                                           bearing_deg)
        bits, record = enc.indices, enc.record
        action = (float(v_mps), float(w_radps))
        cand_raw = math.nan
        like = math.nan
        retrieved, source = False, None
        trial = None
        if not learn:
            cand_raw, cols = self._trial_anomaly(bits, record)
            trial = (cols, cand_raw)
            like = self._peek_likelihood(cand_raw)
            if guard and like > self.config.likelihood_threshold and self._step > 0:
                j, remembered = self.retrieve(self._prev_bits)
                if j is not None:
                    retrieved, source = True, int(self.memory_index[j])
                    action = remembered
                    enc = self.encoder.encode_detailed(category, depth_or_min_depth, *action,
                                                       bearing_deg)
                    bits, record = enc.indices, enc.record
                    trial = None
        # (the HTM's MultiEncoder is built from this encoder's config: the same bits)
        raw, predictions = self._compute(record, learn, bits, trial)
        if self._step > 0:
            # the first record after a reset is unpredicted by construction (raw anomaly 1):
            # it is kept out of the likelihood's history
            committed_like = float(self.likelihood.compute(self._last_guard_anomaly))
            if learn:
                like = committed_like
        else:
            like = 0.5
        pv, pw = predictions['tran'], predictions['rot']
        v_next = pv.for_step(1) / _M_TO_CM
        w_next = pw.for_step(1) / _RAD_TO_DEG
        if self.config.readout == 'columns' and not learn and raw < 0.5:
            # (after a burst, e.g. the first record after a reset, the predicted columns are
            # the union of every learned continuation: the classifier's value is kept)
            decoded = self._column_readout()
            if decoded is not None:
                v_next, w_next = decoded
        prob_v = float(pv.probabilities[0, pv.bucket[0]]) if pv.bucket[0] >= 0 else math.nan
        prob_w = float(pw.probabilities[0, pw.bucket[0]]) if pw.bucket[0] >= 0 else math.nan
        out = NavPrediction(v_mps=float(v_next), w_radps=float(w_next), raw_anomaly=raw,
                            likelihood=float(like), log_likelihood=float(log_likelihood(like))
                            if math.isfinite(like) else math.nan,
                            retrieved=retrieved, retrieved_from=source,
                            input_v_mps=action[0], input_w_radps=action[1],
                            candidate_raw_anomaly=cand_raw, v_probability=prob_v,
                            w_probability=prob_w, step=self._step)
        self._step += 1
        self._prev_action = action
        self._prev_bits = bits
        self._prev_probs = {name: p.probabilities[0].copy() for name, p in predictions.items()}
        return out

    # ---- training ---------------------------------------------------------------------------
    def _encoded(self, recs) -> list:
        """(SP input bits, {field: (bucket, value)}) of each record, computed once for the
        training passes."""
        h = self.htm
        out = []
        for r in recs:
            rec = self._record(*r)
            targets = {name: (h._value_encoders[name].bucket_index(rec[name]), float(rec[name]))
                       for name in h.predictors}
            out.append((h.encoder.encode(rec), targets))
        return out

    def _learn_pass(self, encoded) -> None:
        """One training pass (after a reset): SP, TM and predictors learn each record, as
        :meth:`step` with ``learn=True`` does (the likelihood is refitted after training)."""
        h = self.htm
        self.reset()
        for bits, targets in encoded:
            cols = h.sp.compute(bits, learn=True)
            h.tm.compute(cols, learn=True)
            cells = self._predictor_cells(cols)
            for name, pred in h.predictors.items():
                b, x = targets[name]
                pred.compute(cells, bucket_index=b, actual_value=x, learn=True, infer=False)
        self.reset()

    def _frozen_cells(self, encoded, guard: bool = False) -> list:
        """(TM active cells, {field: (bucket, value)}, TM guard anomaly or NaN) of each
        record of one sequence with SP and TM frozen (after a reset): the same every pass
        while they do not learn.  ``encoded``: :meth:`_encoded`; ``guard``: compute the TM
        part of the guard anomaly (:meth:`_guard_anomaly`)."""
        h = self.htm
        self.reset()
        out = []
        for bits, targets in encoded:
            cols = h.sp.compute(bits, learn=False)
            g = (self._guard_anomaly(cols, learn=False) if guard
                 else math.nan)
            h.tm.compute(cols, learn=False)
            out.append((self._predictor_cells(cols).copy(), targets, g))
        self.reset()
        return out

    def _replay_predictors(self, frozen, learn: bool) -> float:
        """One predictor pass over :meth:`_frozen_cells` (``learn``), or (not ``learn``) the
        share of records whose next command the predictors give from the frozen cells."""
        h = self.htm
        if learn:
            for pred in h.predictors.values():
                pred.reset()
            for cells, targets, _ in frozen:
                for name, pred in h.predictors.items():
                    b, x = targets[name]
                    pred.compute(cells, bucket_index=b, actual_value=x, learn=True, infer=False)
            for pred in h.predictors.values():
                pred.reset()
            return math.nan
        ok = 0
        for (cells, _, _), (_, nxt, _) in zip(frozen[:-1], frozen[1:]):
            ok += all(h.predictors[name].infer(cells).bucket[0] == nxt[name][0]
                      for name in h.predictors)
        return ok / max(1, len(frozen) - 1)

    def predict_sequence(self, samples, guard: bool = False) -> list:
        """Offline batch one-step-ahead prediction (the Nav-HTM paper's offline validation): reset,
        then one :meth:`step` per sample without learning; prediction i is for sample i+1."""
        self.reset()
        out = [self.step(*s, learn=False, guard=guard) for s in _as_records(samples)]
        self.reset()
        return out

    def same_command(self, a, b) -> bool:
        """Same bucket of both speed fields (the encoder's resolution, ~0.43 cm/s)."""
        if not all(math.isfinite(float(x)) for x in (*a, *b)):
            return False
        f_v, f_w = self.encoder.multi.field('tran'), self.encoder.multi.field('rot')
        same_v = f_v.bucket_index(float(a[0]) * _M_TO_CM) == \
            f_v.bucket_index(float(b[0]) * _M_TO_CM)
        return same_v and f_w.bucket_index(float(a[1]) * _RAD_TO_DEG) == \
            f_w.bucket_index(float(b[1]) * _RAD_TO_DEG)

    def train(self, samples, passes: int = 6, stop_when_exact: bool = True) -> TrainReport:
        """Learn one demonstration: up to ``passes`` passes (reset before each), then the
        demonstration memory and a calibration pass of the likelihood.

        A single pass only grows the first segments (every column bursts once); the TM
        predicts the sequence after a few passes over the same samples.  Default 6 passes
        (measured with predictors without their own passes: 2 clean actions above P_th after
        3-5 passes and none after 6).  Then up to ``config.predictor_passes`` passes train only the
        predictors on the frozen TM (see :class:`NavHTMConfig`).  With ``stop_when_exact``
        training stops after the first pass (at least the second) after which every next
        command of the demonstration is predicted exactly.  The records are encoded once;
        each HTM pass is followed by one frozen pass (SP and TM without learning) whose
        active cells check the predictions, feed the predictor-only passes and, after the
        last pass (one more frozen pass), the likelihood's calibration (the guard anomalies
        :meth:`step` would commit).  Measured on corridor demonstration 1: 6 HTM passes and 8
        predictor passes, about 1.9 s here (2 cores, load average 3.4).

        Parameters
        ----------
        samples : sequence of (category, min_depth m, v m/s, w rad/s), or an object with
            ``records()`` (e.g. :class:`nav_htm.dataset.Demonstration`)
        passes : int
            Maximum number of passes.
        """
        if isinstance(passes, bool) or not isinstance(passes, (int, np.integer)) or passes < 1:
            raise ValueError(f'passes must be an int >= 1, got {passes!r}')
        recs = _as_records(samples)
        if len(recs) < 2:
            raise ValueError(f'a demonstration needs at least 2 samples, got {len(recs)}')
        t0 = time.perf_counter()
        encoded = self._encoded(recs)
        exact = []
        frozen = None
        for k in range(int(passes)):
            if k < self.config.htm_passes:
                self._learn_pass(encoded)
                frozen = None
            else:
                frozen = frozen or self._frozen_cells(encoded)
                self._replay_predictors(frozen, learn=True)
            frozen = frozen or self._frozen_cells(encoded)
            exact.append(self._replay_predictors(frozen, learn=False))
            if stop_when_exact and k >= 1 and exact[-1] == 1.0:
                break
        if self.config.predictor_passes and exact[-1] < 1.0:
            for _ in range(int(self.config.predictor_passes)):
                self._replay_predictors(frozen, learn=True)
                exact.append(self._replay_predictors(frozen, learn=False))
                if exact[-1] == 1.0:
                    break
        keys, acts, idx = [], [], []
        for i in range(1, len(recs)):
            key = np.zeros(self.encoder.width, dtype=np.uint8)
            key[self.encode(*recs[i - 1])] = 1
            keys.append(key)
            acts.append((float(recs[i][2]), float(recs[i][3])))
            idx.append(i)
        self.memory_keys = np.asarray(keys, dtype=np.uint8)
        self.memory_actions = np.asarray(acts, dtype=np.float64)
        self.memory_index = np.asarray(idx, dtype=np.int64)
        self.trained_samples = len(recs)
        # calibration: the likelihood's distribution from the trained model's own scores
        # (the guard anomalies of the frozen pass are those step() commits without learning;
        # the first record after a reset stays out of the history)
        self.likelihood = AnomalyLikelihood(self.config.likelihood)
        frozen = self._frozen_cells(encoded, guard=True)     # the same cells, with the guard
        guards = []
        for (cells, _, _), (_, targets, tm_guard) in zip(frozen[:-1], frozen[1:]):
            probs = {name: pred.infer(cells).probabilities[0]
                     for name, pred in self.htm.predictors.items()}
            guards.append(self._combined(tm_guard, {k: b for k, (b, _) in targets.items()},
                                         probs))
        while self.likelihood.iteration < self.config.likelihood.probationary_period:
            for g in guards:
                self.likelihood.compute(g)
        self.reset()
        return TrainReport(passes=len(exact), exact_after_pass=tuple(exact),
                           samples=len(recs), seconds=time.perf_counter() - t0)

    # ---- persistence ------------------------------------------------------------------------
    def _nav_arrays(self) -> dict:
        arrays = {'memory_keys': self.memory_keys, 'memory_actions': self.memory_actions,
                  'memory_index': self.memory_index}
        for k, v in self.likelihood.get_state().items():
            arrays[f'likelihood/{k}'] = np.asarray(v)
        return arrays

    def save(self, directory, overwrite: bool = False) -> Path:
        """Write the model into ``directory`` (created if needed) atomically (module doc).

        Refuses (ValueError) to write over a manifest that is not a NavHTM manifest of this
        version unless ``overwrite``.
        """
        d = Path(directory)
        d.mkdir(parents=True, exist_ok=True)
        man = d / MANIFEST
        old = None
        if man.exists():
            try:
                old = _read_manifest(man)
            except ValueError as exc:
                if not overwrite:
                    raise ValueError(f'refusing to overwrite {man}: {exc}; pass '
                                     'overwrite=True') from None
        token = secrets.token_hex(6)
        htm_name, nav_name = f'htm-{token}.npz', f'nav-{token}.npz'
        try:
            self.htm.save(d / htm_name)
            save_state(d / nav_name, MODEL_KIND, MODEL_VERSION,
                       {'config': self.config.to_json(), 'seed': self.seed,
                        'trained_samples': self.trained_samples}, self._nav_arrays())
            manifest = {'kind': MODEL_KIND, 'version': MODEL_VERSION, 'htm': htm_name,
                        'nav': nav_name}
            with atomic_open(man, 'w') as fh:
                json.dump(manifest, fh, sort_keys=True)
        except BaseException:
            for name in (htm_name, nav_name):
                try:
                    os.unlink(d / name)
                except OSError:
                    pass
            raise
        if old is not None:
            for key in ('htm', 'nav'):
                if old[key] not in (htm_name, nav_name):
                    try:
                        os.unlink(d / old[key])
                    except OSError:
                        pass
        return d

    @classmethod
    def load(cls, directory) -> 'NavHTM':
        """Read a model written by :meth:`save`; ValueError for anything else."""
        from htm_core.pipeline import HTMModel
        d = Path(directory)
        man = _read_manifest(d / MANIFEST)
        htm = HTMModel.load(d / man['htm'])
        cfg_json, arrays = load_state(d / man['nav'], MODEL_KIND, MODEL_VERSION)
        try:
            config = NavHTMConfig.from_json(cfg_json['config'])
            self = cls(config, seed=int(cfg_json['seed']), _htm=htm)
            self.trained_samples = int(cfg_json['trained_samples'])
            keys = np.asarray(arrays['memory_keys'], dtype=np.uint8)
            acts = np.asarray(arrays['memory_actions'], dtype=np.float64)
            idx = np.asarray(arrays['memory_index'], dtype=np.int64)
            lk = {k.split('/', 1)[1]: v for k, v in arrays.items()
                  if k.startswith('likelihood/')}
            self.likelihood = AnomalyLikelihood.from_state(config.likelihood, lk)
        except (KeyError, TypeError, IndexError) as exc:
            raise ValueError(f'{d}: model state does not fit ({exc!r})') from None
        m = keys.shape[0]
        if keys.ndim != 2 or keys.shape[1] != self.encoder.width or acts.shape != (m, 2) \
                or idx.shape != (m,) or not np.all(np.isfinite(acts)):
            raise ValueError(f'{d}: memory arrays have wrong shapes or values')
        self.memory_keys, self.memory_actions, self.memory_index = keys, acts, idx
        if htm.config.sp.input_size != self.encoder.width:
            raise ValueError(f'{d}: HTM input size differs from the encoder width')
        return self


def _read_manifest(path: Path) -> dict:
    data = read_manifest(path, 'kind', MODEL_KIND, MODEL_VERSION, 'NavHTM')
    for key in ('htm', 'nav'):
        name = data.get(key)
        if not isinstance(name, str) or '/' in name or not name.endswith('.npz'):
            raise ValueError(f'{path}: bad {key!r} entry {name!r}')
    return data


def load_config(directory) -> NavHTMConfig:
    """The :class:`NavHTMConfig` of a model written by :meth:`NavHTM.save` (e.g. for the
    encoder node to encode with the model's layout); ValueError when there is none."""
    d = Path(directory)
    man = _read_manifest(d / MANIFEST)
    cfg_json, _ = load_state(d / man['nav'], MODEL_KIND, MODEL_VERSION)
    try:
        return NavHTMConfig.from_json(cfg_json['config'])
    except (KeyError, TypeError) as exc:
        raise ValueError(f'{d}: model config does not fit ({exc!r})') from None


def exact_share(predictions: Sequence[NavPrediction], commands, model: NavHTM) -> float:
    """Share of predictions i equal (same buckets) to command i+1."""
    ok = [model.same_command((p.v_mps, p.w_radps), c)
          for p, c in zip(predictions[:-1], list(commands)[1:])]
    return float(np.mean(ok)) if ok else math.nan
