"""The arm HTM of the arm paper (Fig. 2): scalar encoders per field -> Spatial Pooler ->
Temporal Memory -> SDR classifier predicting one field 1..10 steps ahead, learning online at
every 20 ms control step, with the prediction filters of eqs. (1) and (2).

Parameters are Table I (:func:`htm_core.params.arm_htm`).  A field is named
``<joint or muscle unit>.<quantity>``, e.g. ``elbow.position`` (rad),
``biceps_brevis.force`` (N), ``biceps_longus.motor_position`` (m),
``biceps_longus.setpoint`` (m) or ``stimulus_knob.position`` (rad); see
:mod:`arm_conditioning.dataset` for where each comes from.

The model is saved as one versioned ``.npz`` (:meth:`htm_core.pipeline.HTMModel.save`,
written atomically; no pickle); the filters' short history is not part of it.
"""
from __future__ import annotations

from dataclasses import dataclass, field
import math
from typing import Mapping

import numpy as np

from htm_core.params import arm_htm
from htm_core.pipeline import HTMModel

from .filters import MEDIAN_DELAY_STEPS, PredictionFilters

__all__ = ['CONTROL_PERIOD', 'FieldEncoding', 'ArmModelConfig', 'ArmStep', 'ArmHTM']

CONTROL_PERIOD = 0.02      # s: the Myorobotics control cycle the HTM runs in (50 Hz)


@dataclass(frozen=True)
class FieldEncoding:
    """One input field: its name, the value range of its scalar encoder (field units), the
    encoder's bits ``n`` and active bits ``w`` (odd)."""

    name: str
    minval: float
    maxval: float
    n: int = 272
    w: int = 21

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name:
            raise ValueError(f'field name must be a non-empty string, got {self.name!r}')
        lo, hi = float(self.minval), float(self.maxval)
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise ValueError(f'field {self.name}: expected finite minval < maxval, got '
                             f'[{self.minval}, {self.maxval}]')
        if int(self.w) < 1 or int(self.w) % 2 == 0 or int(self.n) <= int(self.w):
            raise ValueError(f'field {self.name}: need odd w >= 1 and n > w, got n={self.n}, '
                             f'w={self.w}')
        object.__setattr__(self, 'minval', lo)
        object.__setattr__(self, 'maxval', hi)
        object.__setattr__(self, 'n', int(self.n))
        object.__setattr__(self, 'w', int(self.w))

    def as_dict(self) -> dict:
        return {'name': self.name, 'minval': self.minval, 'maxval': self.maxval, 'n': self.n,
                'w': self.w}


@dataclass(frozen=True)
class ArmModelConfig:
    """What defines an :class:`ArmHTM`: input fields (in bit order), the predicted field (one
    of them), horizons in steps, encoder buckets per predictor bucket (None: about 48
    predictor buckets), the classifier rate, seeds, and the Temporal Memory: ``tm`` =
    'backtracking' (NuPIC's, which the paper's OPF model ran) or 'plain' (htm.core's rules)."""

    fields: tuple
    predicted_field: str
    steps: tuple = tuple(range(1, 11))
    predictor_bucket_width: int = None
    classifier_alpha: float = 0.1
    sp_seed: int = 1956
    tm_seed: int = 1960
    tm: str = 'backtracking'

    def __post_init__(self):
        if self.tm not in ('backtracking', 'plain'):
            raise ValueError(f"tm must be 'backtracking' (NuPIC's OPF TM) or 'plain', got "
                             f'{self.tm!r}')
        fields = tuple(f if isinstance(f, FieldEncoding) else FieldEncoding(**f)
                       for f in self.fields)
        object.__setattr__(self, 'fields', fields)
        object.__setattr__(self, 'steps', tuple(int(s) for s in self.steps))
        names = [f.name for f in fields]
        if self.predicted_field not in names:
            raise ValueError(f'predicted field {self.predicted_field!r} is not an input '
                             f'field: {names}')
        if self.predictor_bucket_width is None:   # the parameter set's choice, made explicit
            target = fields[names.index(self.predicted_field)]
            object.__setattr__(self, 'predictor_bucket_width', arm_htm(
                [target.as_dict()], target.name).predictor_bucket_width)
        if not self.steps or any(s < 1 for s in self.steps) or \
                list(self.steps) != sorted(set(self.steps)):
            raise ValueError(f'steps must be ascending distinct horizons >= 1, got '
                             f'{self.steps}')

    @property
    def field_names(self) -> tuple:
        return tuple(f.name for f in self.fields)

    def model_params(self):
        """The :class:`htm_core.params.ModelParams` of this model (Table I)."""
        p = arm_htm([f.as_dict() for f in self.fields], self.predicted_field, self.steps,
                    self.predictor_bucket_width, self.classifier_alpha, tm=self.tm)
        return p.with_changes(sp_seed=self.sp_seed, tm_seed=self.tm_seed)

    def to_dict(self) -> dict:
        return {'fields': [f.as_dict() for f in self.fields],
                'predicted_field': self.predicted_field, 'steps': list(self.steps),
                'predictor_bucket_width': self.predictor_bucket_width,
                'classifier_alpha': self.classifier_alpha, 'sp_seed': self.sp_seed,
                'tm_seed': self.tm_seed, 'tm': self.tm}

    def write(self, path, about: Mapping = None) -> None:
        """Write this config as YAML (atomically): ``model:`` this config, ``about:`` any
        JSON-able notes (e.g. how the field search scored it), which :meth:`read` ignores."""
        import yaml
        from sensorimotor_common.atomic import atomic_open
        body = {'model': self.to_dict()}
        if about:
            body['about'] = dict(about)
        with atomic_open(path, 'w') as fh:
            fh.write('# arm HTM model config: input fields (bit order), predicted field, '
                     'horizons\n')
            yaml.safe_dump(body, fh, sort_keys=False)

    @classmethod
    def read(cls, path) -> 'ArmModelConfig':
        """The config in a YAML file written by :meth:`write`; ValueError naming the file."""
        import yaml
        try:
            with open(path, encoding='utf-8') as fh:
                body = yaml.safe_load(fh)
        except FileNotFoundError:
            raise ValueError(f'model config file {path} does not exist') from None
        except (OSError, yaml.YAMLError) as exc:
            raise ValueError(f'cannot read the model config {path}: '
                             f'{str(exc).splitlines()[0]}') from None
        if not isinstance(body, Mapping) or 'model' not in body:
            raise ValueError(f'{path}: expected a YAML mapping with a model: section')
        try:
            return cls.from_dict(body['model'])
        except ValueError as exc:
            raise ValueError(f'{path}: {exc}') from None

    @classmethod
    def from_dict(cls, d: Mapping) -> 'ArmModelConfig':
        """From :meth:`to_dict` (e.g. the field search's winner file); ValueError if bad."""
        if not isinstance(d, Mapping):
            raise ValueError(f'an arm model config must be a mapping, got {type(d).__name__}')
        known = {'fields', 'predicted_field', 'steps', 'predictor_bucket_width',
                 'classifier_alpha', 'sp_seed', 'tm_seed', 'tm'}
        extra = set(d) - known
        if extra:
            raise ValueError(f'unknown arm model config keys {sorted(extra)}; known: '
                             f'{sorted(known)}')
        try:
            return cls(**{k: (tuple(v) if k in ('fields', 'steps') else v)
                          for k, v in d.items()})
        except TypeError as exc:
            raise ValueError(f'bad arm model config: {exc}') from None


@dataclass
class ArmStep:
    """One step's output.

    value : (H,) float64     raw prediction of the predicted field for t + k*period, per
                             horizon k of ``steps`` (NaN: nothing learned yet)
    mean3 : (H,) float64     eq. (1) (target t + k*period)
    median5 : (H,) float64   eq. (2), the filtered value for target t + (k - 2)*period
    anomaly : float          fraction of active columns that were not predicted
    learned : bool           whether this step learned
    """

    value: np.ndarray
    mean3: np.ndarray
    median5: np.ndarray
    anomaly: float
    learned: bool
    active_cells: np.ndarray = field(repr=False, default=None)

    def at(self, k: int, steps: tuple) -> float:
        """Raw prediction ``k`` steps ahead."""
        return float(self.value[steps.index(k)])


class ArmHTM:
    """Encoders -> SP -> TM -> SDR classifier over the arm's fields (see module doc)."""

    median5_delay_steps = MEDIAN_DELAY_STEPS

    def __init__(self, config: ArmModelConfig, _model: HTMModel = None):
        if not isinstance(config, ArmModelConfig):
            raise ValueError(f'expected an ArmModelConfig, got {type(config).__name__}')
        self.config = config
        self.model = _model if _model is not None else HTMModel(
            config.model_params().model_config())
        self.filters = PredictionFilters(len(config.steps))
        self._no_prediction = np.full(len(config.steps), np.nan)

    @property
    def steps(self) -> tuple:
        return self.config.steps

    @property
    def field_names(self) -> tuple:
        return self.config.field_names

    @property
    def predicted_field(self) -> str:
        return self.config.predicted_field

    def record_from(self, values: Mapping) -> dict:
        """The model's record from a mapping holding (at least) every input field; ValueError
        naming the field when one is missing or not a finite number."""
        record = {}
        for name in self.config.field_names:
            if name not in values:
                raise ValueError(f'missing field {name!r}')
            v = values[name]
            try:
                x = float(v)
            except (TypeError, ValueError):
                raise ValueError(f'field {name!r} is not a number: {v!r}') from None
            if not math.isfinite(x) or isinstance(v, bool):
                raise ValueError(f'field {name!r} is not a finite number: {v!r}')
            record[name] = x
        return record

    def step(self, values: Mapping, learn: bool = True) -> ArmStep:
        """Encode one step's field values, run SP + TM (learning when ``learn``), predict
        every horizon and filter.  ValueError (nothing changed) for a bad record."""
        record = self.record_from(values)
        result = self.model.compute(record, learn=learn)
        pred = result.predictions[self.config.predicted_field]
        value = np.asarray(pred.value, dtype=np.float64) if pred is not None \
            else self._no_prediction.copy()
        mean3, median5 = self.filters.update(value)
        return ArmStep(value, mean3, median5, float(result.raw_anomaly), bool(learn),
                       result.active_cells)

    def reset(self) -> None:
        """Start of a new sequence: TM and predictor histories and the filters cleared
        (learned synapses kept)."""
        self.model.reset()
        self.filters.reset()

    def save(self, path, overwrite: bool = False) -> None:
        """Write the model atomically to ``path`` (.npz).  An earlier HTM model file there is
        replaced; any other file is kept (ValueError) unless ``overwrite``."""
        self.model.save(path, overwrite=overwrite)

    @classmethod
    def load(cls, path) -> 'ArmHTM':
        """Rebuild a saved model; ValueError if the file is not an arm model of this kind."""
        from htm_core.pipeline import tm_kind
        model = HTMModel.load(path)
        cfg = model.config
        enc = cfg.encoder or {}
        try:
            fields = tuple(FieldEncoding(name, e['minval'], e['maxval'], e['n'], e['w'])
                           for name, e in enc['fields'])
            steps = tuple(cfg.predictor.steps)
            target = cfg.predicted_field
            config = ArmModelConfig(fields, target, steps,
                                    predictor_bucket_width=cfg.predictor_bucket_width,
                                    classifier_alpha=cfg.predictor.alpha,
                                    sp_seed=cfg.sp_seed, tm_seed=cfg.tm_seed,
                                    tm=tm_kind(cfg.tm))
        except (KeyError, TypeError, AttributeError, ValueError) as exc:
            raise ValueError(f'{path}: not an arm HTM model ({exc})') from None
        if config.model_params().model_config().to_json() != cfg.to_json():
            raise ValueError(f'{path}: not an arm HTM model (its parameters are not Table '
                             'I\'s arm set)')
        return cls(config, _model=model)
