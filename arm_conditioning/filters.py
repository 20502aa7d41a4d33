"""The prediction filters of the arm paper: eq. (1), a mean over stored outputs, and eq. (2),
a median that needs predictions of later steps.

The HTM outputs, at every step ``t``, a prediction ``p_k(t)`` for each horizon ``k`` (the
value expected at ``t + k``).  Both filters work along the stream of one horizon's outputs:

eq. (1), online::

    mean3_k(t) = (p_k(t - 2) + p_k(t - 1) + p_k(t)) / 3

the mean of the last three stored outputs, used as the prediction for ``t + k`` at once (it
smooths spikes; a linear trend makes it lag one step behind the raw prediction).

eq. (2), centred median of five::

    median5_k(t) = median(p_k(t - 4), ..., p_k(t))

The paper writes it ``median(p_{t-2}, ..., p_{t+2})`` around the output it filters, so it
needs the outputs of the two steps after that one: the median of the five outputs up to
``t`` is the filtered value of the output made at ``t - 2``, i.e. the prediction for
``t - 2 + k``.  It is known two steps (:data:`MEDIAN_DELAY_STEPS`, 40 ms at 50 Hz) later
than the raw prediction of the same target: a ``k``-step median prediction is a ``k - 2``
step forecast.  (The paper ran it offline for this reason.)

Both are NaN until their window is full or when any output in it is NaN (no prediction yet).
"""
from __future__ import annotations

import numpy as np

__all__ = ['MEAN_WINDOW', 'MEDIAN_WINDOW', 'MEDIAN_DELAY_STEPS', 'PredictionFilters',
           'mean3_series', 'median5_series']

MEAN_WINDOW = 3
MEDIAN_WINDOW = 5
MEDIAN_DELAY_STEPS = (MEDIAN_WINDOW - 1) // 2


class PredictionFilters:
    """Eq. (1) and eq. (2) over a stream of multi-step predictions (see module doc).

    Parameters
    ----------
    n_horizons : int
        Length of each prediction vector (one value per horizon).
    """

    def __init__(self, n_horizons: int):
        if isinstance(n_horizons, bool) or not isinstance(n_horizons, (int, np.integer)) \
                or n_horizons < 1:
            raise ValueError(f'n_horizons must be a positive int, got {n_horizons!r}')
        self._ring = np.full((MEDIAN_WINDOW, int(n_horizons)), np.nan)
        self._count = 0

    @property
    def n_horizons(self) -> int:
        return self._ring.shape[1]

    def update(self, prediction) -> tuple[np.ndarray, np.ndarray]:
        """Store one output ``p(t)`` of shape (H,); return ``(mean3(t), median5(t))``, each
        (H,) float64, in the unit of the prediction (NaN where a window is not full)."""
        p = np.asarray(prediction, dtype=np.float64)
        if p.shape != (self.n_horizons,):
            raise ValueError(f'expected a prediction of shape ({self.n_horizons},), '
                             f'got {p.shape}')
        self._ring[self._count % MEDIAN_WINDOW] = p
        self._count += 1
        return self._window_mean(), self._window_median()

    def _last(self, n: int) -> np.ndarray:
        """The last ``n`` outputs, oldest first, shape (n, H); None when fewer exist."""
        if self._count < n:
            return None
        idx = [(self._count - n + i) % MEDIAN_WINDOW for i in range(n)]
        return self._ring[idx]

    def _window_mean(self) -> np.ndarray:
        w = self._last(MEAN_WINDOW)
        if w is None:
            return np.full(self.n_horizons, np.nan)
        return w.sum(axis=0) / MEAN_WINDOW          # NaN propagates, as wanted

    def _window_median(self) -> np.ndarray:
        w = self._last(MEDIAN_WINDOW)
        if w is None:
            return np.full(self.n_horizons, np.nan)
        out = np.median(w, axis=0)
        out[np.isnan(w).any(axis=0)] = np.nan
        return out

    def reset(self) -> None:
        """Forget the stored outputs (a new sequence)."""
        self._ring[:] = np.nan
        self._count = 0


def mean3_series(p) -> np.ndarray:
    """Eq. (1) over a whole series of one horizon's outputs ``p`` (T,): element t is
    ``mean(p[t-2 : t+1])`` (NaN for t < 2)."""
    p = np.asarray(p, dtype=np.float64)
    out = np.full(p.shape, np.nan)
    if p.size >= MEAN_WINDOW:
        out[MEAN_WINDOW - 1:] = (p[:-2] + p[1:-1] + p[2:]) / MEAN_WINDOW
    return out


def median5_series(p) -> np.ndarray:
    """Eq. (2) over a whole series ``p`` (T,), aligned with the output it filters: element t
    is ``median(p[t-2 : t+3])`` (NaN within two samples of either end, or where a NaN is in
    the window).  In a stream this value is known at t + 2 (see module doc)."""
    p = np.asarray(p, dtype=np.float64)
    out = np.full(p.shape, np.nan)
    if p.size >= MEDIAN_WINDOW:
        windows = np.lib.stride_tricks.sliding_window_view(p, MEDIAN_WINDOW)
        med = np.median(windows, axis=1)
        med[np.isnan(windows).any(axis=1)] = np.nan
        out[MEDIAN_DELAY_STEPS:p.size - MEDIAN_DELAY_STEPS] = med
    return out
