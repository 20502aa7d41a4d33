"""Figures of the arm paper's experiments, computed from arrays (no ROS, no plotting).

Conventions: a prediction made at step ``t`` for horizon ``k`` targets step ``t + k``;
:func:`at_target` lines a horizon's outputs up with the steps they predict.  Errors are
absolute, in the field's unit or in % of a range; "within 10 %" means an absolute error of
at most 10 % of the motion's range (peak to peak), the paper's "+-10 %".
"""
from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np

from .baselines import OnlineARPredictor, PersistencePredictor
from .filters import MEDIAN_DELAY_STEPS

__all__ = ['OnlineRun', 'run_online', 'at_target', 'baseline_predictions', 'repetitions',
           'repetition_errors', 'repetitions_until_within', 'spikes', 'motion_onsets',
           'lift_errors', 'stimulus_onsets', 'SineDynamics', 'pattern_runs']


@dataclass
class OnlineRun:
    """Outputs of the arm HTM over a recording: (T, H) ``raw``, ``mean3``, ``median5`` (as made
    at each step), (T,) ``anomaly``, horizons ``steps``, model step times (s)."""

    raw: np.ndarray
    mean3: np.ndarray
    median5: np.ndarray
    anomaly: np.ndarray
    steps: tuple
    step_seconds: np.ndarray

    def horizon(self, k: int) -> int:
        return self.steps.index(k)


def run_online(model, columns: dict, learn=True, start: int = 0, stop: int = None) -> OnlineRun:
    """Run ``model`` (:class:`~arm_conditioning.model.ArmHTM`) over steps ``start..stop-1``
    of ``columns`` (field -> (T,) array), learning where ``learn`` (bool or (T,) bool)."""
    import time
    names = model.field_names
    T = len(next(iter(columns.values())))
    stop = T if stop is None else stop
    n = stop - start
    H = len(model.steps)
    learn_at = np.broadcast_to(np.asarray(learn, dtype=bool), (T,))
    raw, mean3, median5 = (np.full((n, H), np.nan) for _ in range(3))
    anomaly, seconds = np.full(n, np.nan), np.zeros(n)
    for j, i in enumerate(range(start, stop)):
        t0 = time.perf_counter()
        out = model.step({f: float(columns[f][i]) for f in names}, learn=bool(learn_at[i]))
        seconds[j] = time.perf_counter() - t0
        raw[j], mean3[j], median5[j], anomaly[j] = out.value, out.mean3, out.median5, \
            out.anomaly
    return OnlineRun(raw, mean3, median5, anomaly, tuple(model.steps), seconds)


def at_target(made: np.ndarray, k: int) -> np.ndarray:
    """(T,) outputs made at each step for horizon ``k`` -> (T,) aligned with their targets
    (element ``t`` = the prediction made at ``t - k``; NaN for ``t < k``)."""
    made = np.asarray(made, dtype=float)
    out = np.full(made.shape, np.nan)
    if k < made.size:
        out[k:] = made[:made.size - k]
    return out


def median_at_target(made: np.ndarray, k: int) -> np.ndarray:
    """Eq. (2) outputs (made at each step) aligned with their targets: the median made at
    ``t`` filters the ``k``-step prediction made at ``t - 2``, i.e. targets ``t - 2 + k``."""
    return at_target(made, k - MEDIAN_DELAY_STEPS)


def baseline_predictions(x: np.ndarray, steps, order: int = 10) -> dict:
    """Persistence and online AR(``order``) outputs over a series ``x``: name -> (T, H)."""
    pers, ar = PersistencePredictor(steps), OnlineARPredictor(steps, order=order)
    return {'persistence': np.array([pers.update(v) for v in x]),
            'online AR': np.array([ar.update(v) for v in x])}


def repetitions(x: np.ndarray, min_gap: int) -> np.ndarray:
    """Start indices of the repetitions of a periodic motion: the local maxima of ``x`` at
    least ``min_gap`` steps apart, each the largest within ``min_gap`` around it."""
    x = np.asarray(x, dtype=float)
    peaks = []
    for i in range(1, x.size - 1):
        lo, hi = max(0, i - min_gap), min(x.size, i + min_gap + 1)
        if x[i] == x[lo:hi].max() and x[i] > x[i - 1]:
            if not peaks or i - peaks[-1] >= min_gap:
                peaks.append(i)
    return np.array(peaks, dtype=np.int64)


def repetition_errors(pred_at_target: np.ndarray, x: np.ndarray, starts: np.ndarray) -> list:
    """Per repetition (between successive starts): mean absolute error in % of that
    repetition's range, and the share of its steps within 10 % of the range."""
    rows = []
    for a, b in zip(starts[:-1], starts[1:]):
        seg, p = x[a:b], pred_at_target[a:b]
        span = float(np.ptp(seg)) or 1.0
        err = np.abs(p - seg)
        ok = np.isfinite(err)
        rows.append({'start': int(a), 'steps': int(b - a),
                     'mean_error_pct': float(100 * np.mean(err[ok]) / span) if ok.any()
                     else math.nan,
                     'within_10pct_share': float(np.mean(np.where(ok, err <= 0.1 * span,
                                                                  False)))})
    return rows


def repetitions_until_within(rows: list, share: float = None, mean_pct: float = None):
    """How many repetitions it took: the number of the first repetition from which every
    later one is within 10 %: its mean error at most ``mean_pct`` % of its range (the paper's
    "accuracy better than +-10 %"), or at least ``share`` of its steps within 10 % of the
    range.  None if never."""
    if (share is None) == (mean_pct is None):
        raise ValueError('give one of share and mean_pct')
    ok = [r['within_10pct_share'] >= share if share is not None
          else r['mean_error_pct'] <= mean_pct for r in rows]
    for i in range(len(ok)):
        if all(ok[i:]):
            return i + 1
    return None


def spikes(series: np.ndarray, actual: np.ndarray, factor: float = 1.5) -> int:
    """Spikes of a predicted series: one-step jumps larger than ``factor`` times the largest
    one-step change of the actual motion (physically impossible for the arm)."""
    limit = factor * float(np.nanmax(np.abs(np.diff(actual))))
    jumps = np.abs(np.diff(series))
    return int(np.sum(jumps[np.isfinite(jumps)] > limit))


def motion_onsets(x: np.ndarray, threshold: float = 0.05, min_gap: int = 50) -> np.ndarray:
    """Lift onsets in a series that rests and rises: the step where ``x`` starts rising
    toward a crossing of rest + ``threshold`` of its range (rest = the 5th percentile)."""
    x = np.asarray(x, dtype=float)
    rest, span = float(np.percentile(x, 5)), float(np.ptp(x)) or 1.0
    above = x > rest + threshold * span
    onsets = []
    for i in np.flatnonzero(above[1:] & ~above[:-1]) + 1:
        j = i
        while j > 0 and x[j - 1] < x[j] - 1e-4 * span:
            j -= 1
        if not onsets or j - onsets[-1] >= min_gap:
            onsets.append(j)
    return np.array(onsets, dtype=np.int64)


def lift_errors(pred_at_target: np.ndarray, x: np.ndarray, onsets, onset_steps: int = 25,
                lift_steps: int = 120) -> dict:
    """Mean absolute error in % of the motion's range over the first ``onset_steps`` after
    each onset (the start of the motion) and over ``lift_steps`` (the lift)."""
    span = float(np.ptp(x)) or 1.0
    err = 100 * np.abs(pred_at_target - x) / span
    on = [np.nanmean(err[o:o + onset_steps]) for o in onsets]
    lift = [np.nanmean(err[o:o + lift_steps]) for o in onsets]
    return {'lifts': int(len(onsets)), 'onset_error_pct': float(np.nanmean(on)) if on
            else math.nan, 'lift_error_pct': float(np.nanmean(lift)) if lift else math.nan}


def stimulus_onsets(knob: np.ndarray, threshold: float = 0.3, min_gap: int = 50) -> np.ndarray:
    """Steps where the knob angle (rad) first exceeds ``threshold`` (a turn)."""
    k = np.asarray(knob, dtype=float)
    up = np.flatnonzero((k[1:] > threshold) & (k[:-1] <= threshold)) + 1
    out = []
    for i in up:
        if not out or i - out[-1] >= min_gap:
            out.append(int(i))
    return np.array(out, dtype=np.int64)


@dataclass(frozen=True)
class SineDynamics:
    """A learned sine ``offset + amplitude * sin(2 pi t / period_steps + phase)``: what the
    next value would be from a value and a direction (for judging a recalled motion)."""

    offset: float
    amplitude: float
    period_steps: float

    @classmethod
    def fit(cls, x: np.ndarray, period_steps: float) -> 'SineDynamics':
        """Least-squares offset and amplitude of ``x`` at a known period."""
        t = np.arange(x.size)
        w = 2 * np.pi / period_steps
        A = np.column_stack([np.ones_like(t, dtype=float), np.sin(w * t), np.cos(w * t)])
        c, *_ = np.linalg.lstsq(A, np.asarray(x, float), rcond=None)
        return cls(float(c[0]), float(math.hypot(c[1], c[2])), float(period_steps))

    @property
    def max_step(self) -> float:
        """The largest one-step change of the sine."""
        return self.amplitude * 2 * math.pi / self.period_steps

    def next_value(self, value: float, rising: bool) -> float:
        s = min(1.0, max(-1.0, (value - self.offset) / self.amplitude))
        phi = math.asin(s) if rising else math.pi - math.asin(s)
        return self.offset + self.amplitude * math.sin(phi + 2 * math.pi / self.period_steps)


def pattern_runs(y: np.ndarray, sine: SineDynamics, tol: float = 0.5, min_run: int = 10):
    """Runs of a recalled motion ``y`` that follow the learned sine: step ``i -> i + 1``
    follows it when ``y[i+1]`` lies within ``tol`` times the sine's largest one-step change of
    where the sine goes from ``y[i]`` in ``y``'s current direction.  Returns (start, length)
    of every run of at least ``min_run`` steps, in order."""
    y = np.asarray(y, dtype=float)
    ok = np.zeros(max(0, y.size - 1), dtype=bool)
    for i in range(1, y.size - 1):
        rising = y[i] >= y[i - 1]
        ok[i] = abs(y[i + 1] - sine.next_value(y[i], rising)) <= tol * sine.max_step
    runs, start = [], None
    for i, good in enumerate(ok):
        if good and start is None:
            start = i
        if not good and start is not None:
            if i - start >= min_run:
                runs.append((int(start), int(i - start)))
            start = None
    if start is not None and ok.size - start >= min_run:
        runs.append((int(start), int(ok.size - start)))
    return runs
