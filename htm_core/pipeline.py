"""A complete HTM model: encoder(s) -> Spatial Pooler -> Temporal Memory -> multi-step
predictor -> anomaly likelihood (seed 000 Fig. 2; seed 002 Fig. 2).

``HTMModel.compute`` takes one record (a mapping of field values for a
:class:`~htm_core.encoders.MultiEncoder`, a bare value for a single encoder) or an already
encoded SDR, and returns an :class:`HTMResult`.  The whole state (encoder buckets, SP, TM,
predictor, likelihood, generators) is saved to and restored from one versioned ``.npz`` by
:mod:`htm_core.persistence`; after a round trip the outputs are bit-identical.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Mapping

import numpy as np

from .anomaly_likelihood import AnomalyLikelihood, AnomalyLikelihoodConfig, log_likelihood
from .encoders import MultiEncoder, encoder_from_config
from .persistence import load_state, save_state
from .predictor import MultiStepPredictor, Prediction, PredictorConfig
from .sdr import SDR, as_sparse

__all__ = ['HTMModelConfig', 'HTMResult', 'HTMModel', 'MODEL_KIND', 'MODEL_VERSION']

MODEL_KIND = 'HTMModel'
MODEL_VERSION = 1


@dataclass(frozen=True)
class HTMModelConfig:
    """Everything that defines an :class:`HTMModel`.

    encoder : dict or None
        Encoder config (``Encoder.get_config()``); None = inputs are SDRs of
        ``sp.input_size`` bits.
    sp : SpatialPoolerConfig
    tm : TemporalMemoryConfig
    predictor : PredictorConfig or None
    predicted_field : str or None
        Field of a MultiEncoder whose value the predictor learns (None with a single
        encoder: its value).
    likelihood : AnomalyLikelihoodConfig or None
    sp_seed, tm_seed : int
    predictor_bucket_width : int
        Consecutive encoder buckets merged into one predictor bucket (1 = the encoder's
        own buckets).  The weights cost ``steps x cells x buckets x 4`` bytes once most cells
        have been active, so a fine encoder (e.g. 376 buckets) predicting 10 steps needs a
        coarser predictor; decoded values stay exact averages of the values seen.
    """

    encoder: dict
    sp: object
    tm: object
    predictor: PredictorConfig = None
    predicted_field: str = None
    likelihood: AnomalyLikelihoodConfig = None
    sp_seed: int = 1956
    tm_seed: int = 1960
    predictor_bucket_width: int = 1

    def __post_init__(self):
        w = self.predictor_bucket_width
        if isinstance(w, bool) or not isinstance(w, int) or w < 1:
            raise ValueError(f'predictor_bucket_width must be an int >= 1, got {w!r}')

    def to_json(self) -> dict:
        def dc(x):
            if x is None:
                return None
            d = dataclasses.asdict(x)
            return {k: list(v) if isinstance(v, tuple) else v for k, v in d.items()}
        return {'encoder': self.encoder, 'sp': dc(self.sp), 'tm': dc(self.tm),
                'predictor': dc(self.predictor), 'predicted_field': self.predicted_field,
                'likelihood': dc(self.likelihood), 'sp_seed': self.sp_seed,
                'tm_seed': self.tm_seed, 'predictor_bucket_width': self.predictor_bucket_width}

    @classmethod
    def from_json(cls, d: Mapping) -> 'HTMModelConfig':
        from .spatial_pooler import SpatialPoolerConfig
        from .temporal_memory import TemporalMemoryConfig

        def tup(x):
            return {k: tuple(v) if isinstance(v, list) else v for k, v in x.items()}
        try:
            return cls(
                encoder=d['encoder'], sp=SpatialPoolerConfig(**tup(d['sp'])),
                tm=TemporalMemoryConfig(**tup(d['tm'])),
                predictor=None if d['predictor'] is None else
                PredictorConfig(**tup(d['predictor'])),
                predicted_field=d['predicted_field'],
                likelihood=None if d['likelihood'] is None else
                AnomalyLikelihoodConfig(**d['likelihood']),
                sp_seed=int(d['sp_seed']), tm_seed=int(d['tm_seed']),
                predictor_bucket_width=int(d['predictor_bucket_width']))
        except (KeyError, TypeError, AttributeError) as exc:
            raise ValueError(f'bad HTMModel config: {exc!r}') from None


@dataclass
class HTMResult:
    """Output of one :meth:`HTMModel.compute` step.

    encoding : (k,) int32              active input bits
    active_columns : (c,) int32        SP output
    active_cells : (a,) int32          TM active cells
    raw_anomaly : float                fraction of active columns not predicted
    likelihood : float                 anomaly likelihood (NaN without a likelihood stage)
    log_likelihood : float             ``log(1.0000000001 - L) / log(1e-10)`` (NaN likewise)
    prediction : Prediction or None    per-step distributions and decoded values
    """

    encoding: np.ndarray
    active_columns: np.ndarray
    active_cells: np.ndarray
    raw_anomaly: float
    likelihood: float
    log_likelihood: float
    prediction: Prediction = None

    def predicted(self, step: int = 1) -> float:
        """Decoded value ``step`` records ahead (most likely bucket's actual value)."""
        if self.prediction is None:
            raise ValueError('this model has no predictor')
        return self.prediction.for_step(step)


class HTMModel:
    """Encoder -> SP -> TM -> predictor -> likelihood (see module doc)."""

    def __init__(self, config: HTMModelConfig, _parts=None):
        from .spatial_pooler import SpatialPooler
        from .temporal_memory import TemporalMemory
        if not isinstance(config, HTMModelConfig):
            raise ValueError(f'expected an HTMModelConfig, got {type(config).__name__}')
        self.config = config
        self._validate(config)
        if _parts is not None:
            self.encoder, self.sp, self.tm, self.predictor, self.likelihood = _parts
        else:
            self.encoder = None if config.encoder is None else encoder_from_config(
                config.encoder)
            self.sp = SpatialPooler(config.sp, seed=config.sp_seed)
            self.tm = TemporalMemory(config.tm, seed=config.tm_seed)
            self.predictor = None if config.predictor is None else MultiStepPredictor(
                config.predictor)
            self.likelihood = None if config.likelihood is None else AnomalyLikelihood(
                config.likelihood)
        self._value_encoder = self._find_value_encoder()

    @staticmethod
    def _validate(config: HTMModelConfig) -> None:
        n_cols = int(np.prod(config.sp.column_dimensions))
        if n_cols != config.tm.column_count:
            raise ValueError(f'SP has {n_cols} columns but TM expects {config.tm.column_count}')
        if config.encoder is not None:
            enc = encoder_from_config(config.encoder)
            if enc.width != config.sp.input_size:
                raise ValueError(f'encoder width {enc.width} != SP input size '
                                 f'{config.sp.input_size}')
            if config.predicted_field is not None:
                if not isinstance(enc, MultiEncoder):
                    raise ValueError('predicted_field needs a MultiEncoder')
                enc.field(config.predicted_field)
        if config.predictor is not None:
            cells = config.tm.column_count * config.tm.cells_per_column
            if config.predictor.num_inputs != cells:
                raise ValueError(f'predictor num_inputs {config.predictor.num_inputs} != TM '
                                 f'cells {cells}')

    def _find_value_encoder(self):
        if self.encoder is None:
            return None
        if isinstance(self.encoder, MultiEncoder):
            if self.config.predicted_field is None:
                return None
            return self.encoder.field(self.config.predicted_field)
        return self.encoder

    # ---- compute ------------------------------------------------------------------------
    def encode(self, record) -> tuple:
        """(active input bits, predicted value or None) of one record."""
        if isinstance(record, SDR):
            if record.width != self.config.sp.input_size:
                raise ValueError(f'SDR width {record.width}: expected '
                                 f'{self.config.sp.input_size}')
            return record.sparse, None
        if isinstance(record, np.ndarray):
            return as_sparse(record, self.config.sp.input_size), None
        if self.encoder is None:
            raise ValueError('this model has no encoder: pass an SDR or an index array')
        if isinstance(self.encoder, MultiEncoder):
            if not isinstance(record, Mapping):
                raise ValueError('expected a mapping of field name -> value')
            bits = self.encoder.encode(record)
            value = None
            if self.config.predicted_field is not None:
                value = record[self.config.predicted_field]
            return bits, value
        return self.encoder.encode(record), record

    def compute(self, record, learn: bool = True, value=None, external_active=None) -> HTMResult:
        """Run one record through the model.

        Parameters
        ----------
        record : mapping, value, SDR or int array
            A record for the encoder, or the encoded input itself.
        learn : bool
            Learning in SP, TM and predictor (the likelihood always updates).
        value : float, optional
            The predicted field's value when ``record`` is already an SDR (the predictor
            learns only when a value is known).
        external_active : int array, optional
            External distal input of the TM (motor efference copy).
        """
        bits, rec_value = self.encode(record)
        if value is None:
            value = rec_value
        active_columns = self.sp.compute(bits, learn=learn)
        if external_active is None:
            self.tm.compute(active_columns, learn=learn)
        else:
            self.tm.compute(active_columns, learn=learn, external_active=external_active)
        raw = float(self.tm.anomaly)
        cells = np.asarray(self.tm.active_cells, dtype=np.int32)
        prediction = None
        num_value = math.nan
        if value is not None and not isinstance(value, (str, bool)):
            try:
                num_value = float(value)
            except (TypeError, ValueError):
                num_value = math.nan
        if self.predictor is not None:
            bucket = None
            if value is not None and self._value_encoder is not None:
                enc_bucket = self._value_encoder.bucket_index(value)
                actual = self._value_encoder.bucket_value(enc_bucket) \
                    if math.isnan(num_value) else num_value
                bucket = enc_bucket // self.config.predictor_bucket_width
            do_learn = learn and bucket is not None
            prediction = self.predictor.compute(cells, bucket_index=bucket,
                                                actual_value=actual if do_learn else None,
                                                learn=do_learn, infer=True)
        like = logl = math.nan
        if self.likelihood is not None:
            like = self.likelihood.compute(raw, num_value)
            logl = log_likelihood(like)
        return HTMResult(np.asarray(bits, dtype=np.int32), np.asarray(active_columns),
                         cells, raw, like, logl, prediction)

    def reset(self) -> None:
        """Start of a new sequence: TM and predictor histories are cleared."""
        self.tm.reset()
        if self.predictor is not None:
            self.predictor.reset()

    # ---- persistence --------------------------------------------------------------------
    def get_state(self) -> dict:
        arrays = {}
        parts = {'sp': self.sp, 'tm': self.tm, 'predictor': self.predictor,
                 'likelihood': self.likelihood, 'encoder': self.encoder}
        for prefix, part in parts.items():
            if part is None:
                continue
            for key, arr in part.get_state().items():
                arrays[f'{prefix}/{key}'] = np.asarray(arr)
        return arrays

    def save(self, path, overwrite: bool = False) -> None:
        """Write the complete state to one ``.npz`` atomically (see htm_core.persistence)."""
        save_state(path, MODEL_KIND, MODEL_VERSION, self.config.to_json(), self.get_state(),
                   overwrite=overwrite)

    @classmethod
    def load(cls, path, expect_config: HTMModelConfig = None) -> 'HTMModel':
        """Rebuild a model saved by :meth:`save`.

        Raises ValueError if the file is not an HTMModel state of this version, if its arrays
        do not fit its config, or if ``expect_config`` is given and differs.
        """
        from .spatial_pooler import SpatialPooler
        from .temporal_memory import TemporalMemory
        cfg_json, arrays = load_state(path, MODEL_KIND, MODEL_VERSION)
        config = HTMModelConfig.from_json(cfg_json)
        if expect_config is not None and expect_config.to_json() != config.to_json():
            raise ValueError(f'{path}: the stored model config differs from the expected one')
        groups = {'sp': {}, 'tm': {}, 'predictor': {}, 'likelihood': {}, 'encoder': {}}
        for name, arr in arrays.items():
            prefix, _, key = name.partition('/')
            if prefix not in groups or not key:
                raise ValueError(f'{path}: unexpected array {name!r}')
            groups[prefix][key] = arr
        try:
            encoder = None if config.encoder is None else encoder_from_config(
                config.encoder, groups['encoder'])
            sp = SpatialPooler.from_state(config.sp, groups['sp'])
            tm = TemporalMemory.from_state(config.tm, groups['tm'])
            predictor = None if config.predictor is None else MultiStepPredictor.from_state(
                config.predictor, groups['predictor'])
            likelihood = None if config.likelihood is None else AnomalyLikelihood.from_state(
                config.likelihood, groups['likelihood'])
        except (KeyError, IndexError, TypeError) as exc:
            raise ValueError(f'{path}: state does not fit its config ({exc!r})') from None
        return cls(config, _parts=(encoder, sp, tm, predictor, likelihood))
