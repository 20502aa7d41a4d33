"""Hierarchical Temporal Memory core: SDRs, encoders, spatial pooler, temporal memory,
multi-step predictor, anomaly likelihood and persistence.  numpy + numba only, no ROS.

The Spatial Pooler, Temporal Memory and the model pipeline are imported on first use
(``htm_core.SpatialPooler`` etc.), so ``import htm_core`` stays light.
"""
from .anomaly_likelihood import (AnomalyLikelihood, AnomalyLikelihoodConfig,  # noqa: F401
                                 log_likelihood)
from .encoders import (CategoryEncoder, DateEncoder, DepthBitEncoder, Encoder,  # noqa: F401
                       MultiEncoder, RandomDistributedScalarEncoder, ScalarEncoder,
                       encoder_from_config)
from .persistence import load_state, save_state  # noqa: F401
from .predictor import MultiStepPredictor, Prediction, PredictorConfig  # noqa: F401
from .sdr import SDR  # noqa: F401

_LAZY = {
    'SpatialPooler': 'spatial_pooler', 'SpatialPoolerConfig': 'spatial_pooler',
    'TemporalMemory': 'temporal_memory', 'TemporalMemoryConfig': 'temporal_memory',
    'HTMModel': 'pipeline', 'HTMModelConfig': 'pipeline', 'HTMResult': 'pipeline',
    'params': None,
}

__all__ = ['SDR', 'Encoder', 'ScalarEncoder', 'RandomDistributedScalarEncoder',
           'CategoryEncoder', 'DateEncoder', 'DepthBitEncoder', 'MultiEncoder',
           'encoder_from_config', 'MultiStepPredictor', 'PredictorConfig', 'Prediction',
           'AnomalyLikelihood', 'AnomalyLikelihoodConfig', 'log_likelihood', 'save_state',
           'load_state', *_LAZY]


def __getattr__(name):
    if name not in _LAZY:
        raise AttributeError(f'module {__name__!r} has no attribute {name!r}')
    import importlib
    if _LAZY[name] is None:
        return importlib.import_module(f'.{name}', __name__)
    return getattr(importlib.import_module(f'.{_LAZY[name]}', __name__), name)
