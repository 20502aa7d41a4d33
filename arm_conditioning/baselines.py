"""Baselines a reader compares the HTM's k-step prediction with (no learning of sequences).

``PersistencePredictor``
    ``x_hat(t + k) = x(t)``: the value now.
``OnlineARPredictor``
    A linear autoregressive model of order ``p`` fitted online by recursive least squares
    with forgetting, predicting each horizon directly::

        x_hat(t + k) = w_k . [x(t), x(t-1), ..., x(t-p+1), 1]

    ``w_k`` is updated when ``x(t + k)`` arrives, from the regressor stored ``k`` steps
    before, so it sees only the past (as the HTM does).  Forgetting factor ``lam`` weights a
    sample ``n`` steps old by ``lam ** n`` (0.999: a memory of about 1000 steps = 20 s).

Both take one value per step through ``update(x) -> (H,) predictions for t + steps``.
"""
from __future__ import annotations

from collections import deque
import math

import numpy as np

__all__ = ['PersistencePredictor', 'OnlineARPredictor']


def _steps(steps) -> tuple:
    steps = tuple(int(s) for s in steps)
    if not steps or any(s < 1 for s in steps):
        raise ValueError(f'steps must be horizons >= 1, got {steps}')
    return steps


class PersistencePredictor:
    """The value now, for every horizon."""

    def __init__(self, steps=tuple(range(1, 11))):
        self.steps = _steps(steps)

    def update(self, x: float) -> np.ndarray:
        return np.full(len(self.steps), float(x))

    def reset(self) -> None:
        pass


class OnlineARPredictor:
    """Direct multi-horizon AR(p) by recursive least squares (see module doc).

    Parameters
    ----------
    steps : tuple of int      horizons in steps
    order : int               number of lags p (default 10 = 200 ms at 50 Hz)
    lam : float               forgetting factor in (0, 1]
    delta : float             initial inverse-covariance scale (P = I / delta)
    """

    def __init__(self, steps=tuple(range(1, 11)), order: int = 10, lam: float = 0.999,
                 delta: float = 1e-4):
        self.steps = _steps(steps)
        if order < 1:
            raise ValueError(f'order must be >= 1, got {order}')
        if not 0 < lam <= 1:
            raise ValueError(f'lam must be in (0, 1], got {lam}')
        self.order, self.lam, self.delta = int(order), float(lam), float(delta)
        self.reset()

    def reset(self) -> None:
        d = self.order + 1
        self._lags = deque(maxlen=self.order)
        self._w = np.zeros((len(self.steps), d))
        self._P = np.stack([np.eye(d) / self.delta for _ in self.steps])
        self._past = deque(maxlen=max(self.steps) + 1)   # regressors of earlier steps

    def _regressor(self):
        if len(self._lags) < self.order:
            return None
        return np.array(list(self._lags)[::-1] + [1.0])

    def update(self, x: float) -> np.ndarray:
        """Learn from the new value ``x(t)``, then predict ``x(t + k)`` for each horizon."""
        x = float(x)
        if not math.isfinite(x):
            raise ValueError(f'expected a finite value, got {x}')
        # learn: the regressor of t - k now has its target x(t)
        for i, k in enumerate(self.steps):
            if len(self._past) >= k and self._past[-k] is not None:
                phi = self._past[-k]
                P = self._P[i]
                Pphi = P @ phi
                gain = Pphi / (self.lam + phi @ Pphi)
                self._w[i] += gain * (x - self._w[i] @ phi)
                self._P[i] = (P - np.outer(gain, Pphi)) / self.lam
        self._lags.append(x)
        phi = self._regressor()
        self._past.append(phi)
        if phi is None:
            return np.full(len(self.steps), x)          # persistence until p lags exist
        return self._w @ phi
