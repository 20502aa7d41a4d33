"""Measurements of an RGB-D frame that the Nav-HTM encoder and the corridor operator share.

The central ROI's minimum depth (the Nav-HTM paper's depth input, Zhang et al. 2018) and the
bearing of the landmark ahead.  The encoder (:mod:`nav_htm.encoding`) turns them into bits; the
scripted operator who stands in for the person at the joystick
(:class:`sim_bridge.corridor_demonstrator.CorridorOperator`) drives by the same measurements,
so a model of its demonstration can take each decision from what the robot perceives.  Both
import them from here: the simulation imports no learner.  ROS-free; numba kernels beside plain
numpy references (the ``*_reference`` functions, for the tests).
"""
from __future__ import annotations

from dataclasses import dataclass
import math
import numbers

import numpy as np
from numba import njit

__all__ = ['BearingParams', 'CAMERA_HFOV_DEG', 'NEAR_DISTANCE_M', 'BEARING_STEPS_DEG',
           'landmark_bearing', 'landmark_bearing_reference', 'roi_bounds', 'roi_min_depth',
           'roi_min_depth_reference']

CAMERA_HFOV_DEG = 57.0
"""deg; horizontal field of view of the Kinect v1 (the corridor world's camera)."""


NEAR_DISTANCE_M = 0.45
"""m; ROI minimum depth below which a landmark counts as reached: the encoder's near echo and
the operator's stop."""

BEARING_STEPS_DEG = (3.0, 8.0)
"""deg; the bearing distinctions the encoder codes and the operator steers by: within the first
the landmark is straight ahead, within the second a little off, beyond it well off."""


@dataclass(frozen=True)
class BearingParams:
    """How :func:`landmark_bearing` finds the landmark pixels.

    band : share of the image height each side of the middle row (0.05).
    saturation : minimal HSV saturation of a coloured landmark pixel (0.35).
    cool : minimal blue-over-red share of a cool-grey landmark pixel's value (0.04).
    near : m; landmark pixels nearer than this are ignored (just passed or reached; 1.0).
    min_share : minimal share of the band's pixels that must be landmark pixels (0.002).
    limit : deg; a bearing beyond this counts as none in view (20).
    """

    band: float = 0.05
    saturation: float = 0.35
    cool: float = 0.04
    near: float = 1.0
    min_share: float = 0.002
    limit: float = 20.0

    # valid range of each parameter
    LIMITS = {'band': (0.0, 0.5), 'saturation': (0.0, 1.0), 'cool': (0.0, 1.0),
              'near': (0.0, 100.0), 'min_share': (0.0, 1.0), 'limit': (0.0, 90.0)}

    def __post_init__(self):
        for name, (lo, hi) in self.LIMITS.items():
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, numbers.Real) or \
                    not (math.isfinite(v) and lo <= v <= hi):
                raise ValueError(f'bearing {name} must be a number in [{lo}, {hi}], got {v!r}')
            object.__setattr__(self, name, float(v))


def roi_bounds(width: int, height: int, roi_size=(64, 48), roi_reference=(640, 480)) -> tuple:
    """Pixel bounds (x0, x1, y0, y1) of the central ROI of a ``width`` x ``height`` image.

    The ROI is ``roi_size`` at ``roi_reference`` scaled by the image size (Zhang et al. 2018:
    64x48 at 640x480), rounded, at least 1 pixel, centred: 16x12 at columns 72-87, rows 54-65 of a
    160x120 image.
    """
    w = max(1, int(round(roi_size[0] * width / roi_reference[0])))
    h = max(1, int(round(roi_size[1] * height / roi_reference[1])))
    x0, y0 = (width - w) // 2, (height - h) // 2
    return x0, x0 + w, y0, y0 + h


def roi_min_depth(depth, roi_size=(64, 48), roi_reference=(640, 480)) -> float:
    """Minimal valid depth in m inside the central ROI (the Nav-HTM paper's depth input).

    Parameters
    ----------
    depth : ndarray, shape (H, W)
        float depth in metres (REP 118: NaN = no reading, +inf = beyond range), or uint16
        depth in millimetres (0 = no reading).  Pixels that are NaN, zero or negative are
        ignored.

    Returns
    -------
    float
        m; NaN when the ROI holds no valid pixel, +inf when every valid pixel is beyond range.
    """
    d = np.asarray(depth)
    if d.ndim != 2 or d.shape[0] < 1 or d.shape[1] < 1:
        raise ValueError(f'depth image must be 2-D (H, W), got shape {d.shape}')
    if not d.dtype.isnative:             # e.g. a big-endian image: the same values, native
        d = d.astype(d.dtype.newbyteorder('='))
    if d.dtype == np.uint16:
        scale = 1e-3
    elif d.dtype.kind == 'f':
        scale = 1.0
    else:
        raise ValueError(f'depth image must be float metres or uint16 millimetres, got dtype '
                         f'{d.dtype}')
    x0, x1, y0, y1 = roi_bounds(d.shape[1], d.shape[0], roi_size, roi_reference)
    found, low = _roi_min_positive(d, y0, y1, x0, x1)
    if not found:
        return float('nan')
    # the minimum of the scaled pixels is the scaled minimum (scaling by a positive factor
    # keeps the order), without converting the ROI first
    return float(low) * scale


@njit(cache=True, nogil=True)
def _roi_min_positive(depth, y0, y1, x0, x1):
    """(any pixel > 0, smallest pixel > 0) of ``depth[y0:y1, x0:x1]`` (NaN compares
    False, so NaN pixels drop out too); :func:`roi_min_depth` without the checks."""
    found = False
    low = depth[0, 0]        # (a value of the dtype; replaced by the first valid pixel)
    for y in range(y0, y1):
        for x in range(x0, x1):
            v = depth[y, x]
            if v > 0 and (not found or v < low):
                low = v
                found = True
    return found, low


def roi_min_depth_reference(depth, roi_size=(64, 48), roi_reference=(640, 480)) -> float:
    """Plain numpy version of :func:`roi_min_depth` (for the tests)."""
    d = np.asarray(depth)
    x0, x1, y0, y1 = roi_bounds(d.shape[1], d.shape[0], roi_size, roi_reference)
    roi = d[y0:y1, x0:x1]
    valid = roi[roi > 0]
    if valid.size == 0:
        return float('nan')
    return float(valid.min()) * (1e-3 if d.dtype.kind == 'u' else 1.0)


def landmark_bearing(color, depth, params: 'BearingParams | None' = None) -> float:
    """Bearing in deg (left positive, REP 103) of the landmark ahead in an RGB-D frame; NaN
    when none is in view.

    The hallway's landmarks (the doors, the chair, the cabinet) stand out from the walls,
    floor and ceiling by colour: in a horizontal band around the middle row (``band`` of the
    height each side), a pixel is a landmark pixel when its HSV saturation is at least
    ``saturation``, or when it is a cool grey (blue above red by ``cool`` of its value, value
    at least 40 %), with a value of at least 8 % and a depth beyond ``near`` (no depth reading
    counts as far).  The bearing is the angle of their mean
    column from the optical axis (column W/2 - 1/2, horizontal field of view
    :data:`CAMERA_HFOV_DEG`); NaN when they are fewer than ``min_share`` of the band or the
    bearing lies beyond ``limit`` (the fields of :class:`BearingParams`).  A numba kernel
    counts the pixels (:func:`landmark_bearing_reference` is the plain version).

    Parameters
    ----------
    color : ndarray uint8 (H, W, 3), RGB.
    depth : ndarray (H, W), float m (NaN / inf / <= 0: no reading) or uint16 mm (0 = none).
    params : BearingParams, optional (default: its defaults, the encoder's).
    """
    c = BearingParams() if params is None else params
    rgb, d, y0, y1, near = _bearing_inputs(color, depth, c)
    count, col_sum = _landmark_columns(rgb, d, y0, y1, np.float64(c.saturation),
                                       np.float64(c.cool), np.float64(near))
    return _bearing_of(count, col_sum, (y1 - y0) * d.shape[1], d.shape[1], c)


def landmark_bearing_reference(color, depth, params: 'BearingParams | None' = None) \
        -> float:
    """Plain numpy version of :func:`landmark_bearing` (for the tests)."""
    c = BearingParams() if params is None else params
    rgb, d, y0, y1, near = _bearing_inputs(color, depth, c)
    band = rgb[y0:y1].astype(np.float64)
    top, low = band.max(axis=2), band.min(axis=2)
    cool = (band[:, :, 2] - band[:, :, 0] >= c.cool * top) & (top >= 0.40 * 255.0)
    landmark = (top >= 0.08 * 255.0) & ((top - low >= c.saturation * top) | cool)
    dz = d[y0:y1].astype(np.float64)
    far = ~((dz <= near) & (dz > 0))             # beyond the gate, or no reading
    xs = np.nonzero(landmark & far)[1]
    return _bearing_of(xs.size, float(xs.sum()), dz.size, d.shape[1], c)


def _bearing_inputs(color, depth, c) -> tuple:
    rgb = np.asarray(color)
    d = np.asarray(depth)
    if rgb.ndim != 3 or rgb.shape[2] != 3 or d.shape != rgb.shape[:2] or d.size == 0:
        raise ValueError(f'colour (H, W, 3) and depth (H, W) of the same size expected, got '
                         f'{rgb.shape} and {d.shape}')
    if rgb.dtype != np.uint8:
        raise ValueError(f'colour must be uint8, got {rgb.dtype}')
    if not d.dtype.isnative:
        d = d.astype(d.dtype.newbyteorder('='))
    if d.dtype != np.uint16 and d.dtype.kind != 'f':
        raise ValueError(f'depth must be float metres or uint16 millimetres, got {d.dtype}')
    h = d.shape[0]
    y0 = min(h - 1, int(round(h * (0.5 - c.band))))
    y1 = max(y0 + 1, int(round(h * (0.5 + c.band))))
    near = c.near * (1000.0 if d.dtype == np.uint16 else 1.0)
    return np.ascontiguousarray(rgb), np.ascontiguousarray(d), y0, y1, near


def _bearing_of(count: int, col_sum: float, band_pixels: int, width: int, c) -> float:
    if count == 0 or count < c.min_share * band_pixels:
        return math.nan
    f = 0.5 * width / math.tan(math.radians(CAMERA_HFOV_DEG) / 2.0)
    bearing = -math.degrees(math.atan((col_sum / count - (width / 2.0 - 0.5)) / f))
    return bearing if abs(bearing) <= c.limit else math.nan


@njit(cache=True, nogil=True)
def _landmark_columns(rgb, depth, y0, y1, saturation, cool, near):
    """(count, sum of their columns) of the landmark pixels beyond ``near`` in rows
    ``y0:y1`` (:func:`landmark_bearing` without the checks)."""
    count = 0
    total = 0.0
    for y in range(y0, y1):
        for x in range(rgb.shape[1]):
            r = np.float64(rgb[y, x, 0])
            g = np.float64(rgb[y, x, 1])
            b = np.float64(rgb[y, x, 2])
            top = max(r, max(g, b))
            low = min(r, min(g, b))
            if top < 0.08 * 255.0:
                continue
            coloured = top - low >= saturation * top
            grey = (b - r >= cool * top) and top >= 0.40 * 255.0
            if not (coloured or grey):
                continue
            z = np.float64(depth[y, x])
            if z <= near and z > 0:
                continue
            count += 1
            total += x
    return count, total
