"""Population code of the sensory input layer: the 10 x 10 x 10 cube (paper eq. 2-3).

Eq. 2 maps each identity ``I_n`` (eq. 1) linearly onto the n-th cube axis,
``s_n^c = (I_n - I_n^min) / (I_n^max - I_n^min) * N_n``.  Read literally that gives [0, N_n]
for N_n neurons indexed 0 .. N_n - 1; we use ``(N_n - 1)`` so that the range maps exactly onto
the neuron indices [0, 9], and clip values outside the range to the border cells.

Eq. 3 (printed ``s^b ~ N(s^c, delta_m)``; Table 2 gives the sensory module's variance as
``delta_s = 1.0``): each neuron ``x = (x_1, x_2, x_3)`` is activated by an unnormalised isotropic
Gaussian around the centre, ``s^b(x) = exp(-|x - s^c|^2 / (2 delta_s))``, peak 1 at the centre.
Optionally cells farther than ``truncate_radius`` from the centre are set to 0 (sparse input).

Decoding (for predictions, not in the paper): the marginal of the cube along each axis is a 1D
Gaussian (the blob is separable); its peak is located by a three-point log-parabola, exact for a
Gaussian, or from one neighbour and the known variance at the cube's border.
"""
from __future__ import annotations

import numpy as np

from docking_predictor.params import PopulationCodeParams


class PopulationCode:
    """Encode identities (I1, I2, I3) into the activation cube and decode them back.

    Parameters
    ----------
    params : cube shape, variance delta_s, identity ranges of eq. 2, truncation.
    """

    def __init__(self, params: PopulationCodeParams = PopulationCodeParams()):
        shape = tuple(int(n) for n in params.shape)
        if len(shape) != 3 or min(shape) < 2:
            raise ValueError(f'cube shape must be three sizes >= 2, got {params.shape}')
        if not params.delta_s > 0:
            raise ValueError(f'delta_s must be > 0, got {params.delta_s}')
        ranges = np.asarray(params.ranges, dtype=np.float64)
        if ranges.shape != (3, 2) or not np.all(ranges[:, 1] > ranges[:, 0]):
            raise ValueError(f'ranges must be three (min, max) pairs with max > min, got '
                             f'{params.ranges}')
        self.params = params
        self.shape = shape
        self.size = int(np.prod(shape))
        self.ranges = ranges
        self._axes = [np.arange(n, dtype=np.float64) for n in shape]

    # eq. 2
    def to_cells(self, identities: np.ndarray) -> np.ndarray:
        """Identities (3,) -> blob centre in cube coordinates (3,), clipped to [0, N_n - 1]."""
        i = self._check_identities(identities)
        lo, hi = self.ranges[:, 0], self.ranges[:, 1]
        n1 = np.array(self.shape, dtype=np.float64) - 1.0
        return np.clip((i - lo) / (hi - lo) * n1, 0.0, n1)

    def from_cells(self, cells: np.ndarray) -> np.ndarray:
        """Cube coordinates (3,) -> identities (3,) (inverse of eq. 2 inside the range)."""
        c = np.asarray(cells, dtype=np.float64)
        lo, hi = self.ranges[:, 0], self.ranges[:, 1]
        return lo + c / (np.array(self.shape, dtype=np.float64) - 1.0) * (hi - lo)

    # eq. 3
    def encode(self, identities: np.ndarray) -> np.ndarray:
        """Identities (I1, I2, I3) -> activation of the cube, (N1 N2 N3,) float64 in [0, 1].

        The flat index is C order: ``index = (x1 * N2 + x2) * N3 + x3``.
        """
        return self.encode_cells(self.to_cells(identities))

    def encode_cells(self, centre: np.ndarray) -> np.ndarray:
        """Blob centre in cube coordinates (3,) -> activation (N1 N2 N3,) float64."""
        c = np.asarray(centre, dtype=np.float64)
        two_var = 2.0 * self.params.delta_s
        g = [(ax - ci) ** 2 for ax, ci in zip(self._axes, c)]
        d2 = g[0][:, None, None] + g[1][None, :, None] + g[2][None, None, :]
        act = np.exp(-d2 / two_var)
        if self.params.truncate_radius is not None:
            act[d2 > self.params.truncate_radius ** 2] = 0.0
        return act.ravel()

    def encode_sequence(self, identities: np.ndarray) -> np.ndarray:
        """(T, 3) identities -> (T, N1 N2 N3) activations."""
        seq = np.asarray(identities, dtype=np.float64)
        if seq.ndim != 2 or seq.shape[1] != 3:
            raise ValueError(f'expected (T, 3) identities, got shape {seq.shape}')
        return np.stack([self.encode(i) for i in seq]) if len(seq) else np.zeros((0, self.size))

    def decode_cells(self, activation: np.ndarray) -> np.ndarray:
        """Activation (N1 N2 N3,) -> blob centre in cube coordinates (3,).

        Works on noisy, non-Gaussian activations (predictions) too: negative values are clipped
        to a small positive floor before the log-parabola.  Raises ValueError on a cube without
        any positive activation or with non-finite values.
        """
        a = np.asarray(activation, dtype=np.float64)
        if a.size != self.size:
            raise ValueError(f'expected {self.size} activations, got {a.size}')
        if not np.all(np.isfinite(a)):
            raise ValueError('activation contains NaN or inf')
        cube = np.maximum(a.reshape(self.shape), 0.0)
        if cube.max() <= 0:
            raise ValueError('activation has no positive value to decode')
        var = self.params.delta_s
        out = np.empty(3)
        for n in range(3):
            m = cube.sum(axis=tuple(k for k in range(3) if k != n))
            floor = 1e-9 * m.max()
            lm = np.log(np.maximum(m, floor))
            k = int(np.argmax(m))
            last = len(m) - 1
            if 0 < k < last:
                den = lm[k - 1] - 2.0 * lm[k] + lm[k + 1]
                off = 0.5 * (lm[k - 1] - lm[k + 1]) / den if den < 0 else 0.0
                out[n] = k + float(np.clip(off, -0.5, 0.5))
            elif k == 0:
                # log m(1) - log m(0) = -(1 - 2c) / (2 var)  =>  c = 1/2 + var * (lm1 - lm0)
                out[n] = float(np.clip(0.5 + var * (lm[1] - lm[0]), 0.0, 0.5))
            else:
                out[n] = float(np.clip(last - 0.5 - var * (lm[last - 1] - lm[last]),
                                       last - 0.5, last))
        return out

    def decode(self, activation: np.ndarray) -> np.ndarray:
        """Activation (N1 N2 N3,) -> identities (I1, I2, I3) (inverse of :meth:`encode`)."""
        return self.from_cells(self.decode_cells(activation))

    def _check_identities(self, identities) -> np.ndarray:
        i = np.asarray(identities, dtype=np.float64)
        if i.shape != (3,):
            raise ValueError(f'expected 3 identities (I1, I2, I3), got shape {i.shape}')
        if not np.all(np.isfinite(i)):
            raise ValueError(f'identities must be finite, got {i}')
        return i


def fit_ranges(identities: np.ndarray, margin: float = 0.05) -> tuple[tuple[float, float], ...]:
    """Eq. 2's (I_n^min, I_n^max) from recorded identities (T, 3), widened by ``margin``."""
    seq = np.asarray(identities, dtype=np.float64)
    if seq.ndim != 2 or seq.shape[1] != 3 or len(seq) < 2:
        raise ValueError(f'expected (T >= 2, 3) identities, got shape {seq.shape}')
    seq = seq[np.all(np.isfinite(seq), axis=1)]
    if len(seq) < 2:
        raise ValueError('fewer than two finite identity rows')
    lo, hi = seq.min(axis=0), seq.max(axis=0)
    span = np.maximum(hi - lo, 1e-9)
    return tuple((float(a - margin * s), float(b + margin * s)) for a, b, s in zip(lo, hi, span))
