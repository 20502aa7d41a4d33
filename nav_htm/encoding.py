"""The sensorimotor encoder of Nav-HTM: the Nav-HTM paper's eq. (13), 1024 bits of perception and
action.

Zhang et al. (2018), Results: every sampling time the image category, the depth in a central
region of interest (ROI) and the two wheel speeds are encoded and concatenated into one 1-D SDR::

    | category 16 | depth 8 | tran. speed 256 | rot. speed 256 | reserved 0 ... 0 |  = 1024 bits
      bits 0-15    16-23     24-279            280-535          536-1023

The paper says the reserved bits "are designed for the additional sensor information"; by
default this encoder uses them for perception fields (:class:`NavEncodingConfig`):

* bits 536-685, a *range* field (``range_bits`` 150), a scalar code of the ROI minimum depth on
  a log scale over [0.2, 4] m (clipped; a missing depth reads as far), 21 active bits, so that
  the model can see how far the landmark in front is (slow-downs and stops depend on that
  distance, which the one near bit cannot tell apart);
* bits 686-790 and 791-832, the category and near echoes (21 bits a category, 21 for far and
  21 for near);
* bits 833-1018, the *landmark bearing* (:func:`sensorimotor_common.rgbd.landmark_bearing`):
  six states of 31 bits, the landmark ahead straight on, slightly or well off to either side,
  or none in view, so that the heading towards the next landmark and the progress of a turn
  are perceived;
* bits 1019-1023 zero.

:data:`PAPER_LAYOUT` is the paper-literal layout, all reserved bits zero.

* category: a scalar code with 3 active bits shifted by the category number, "0111000..." is
  category 1 (:data:`CATEGORIES` gives the numbers: background 0, open door 1, closed door 2,
  chair 3, cabinet 4, the order of the paper's Table 2);
* depth: the custom code of one "least significant" bit, set when the minimal depth inside the
  ROI (64x48 pixels around the centre of a 640x480 image, scaled with the resolution: 16x12 at
  160x120) is below 40 cm; the bit is field bit 7 (bit 23 of the SDR), as
  :class:`htm_core.encoders.DepthBitEncoder` reads "least significant";
* translational (cm/s) and rotational (deg/s) speed: scalar codes of 256 bits with 21 active
  over [-50, 50], the same layout for both, so that 20 cm/s and 20 deg/s give the same bits.

The encoders are :mod:`htm_core.encoders` (ScalarEncoder, DepthBitEncoder, MultiEncoder); this
module adds the SI-unit boundary (m, m/s, rad/s in; cm, cm/s, deg/s inside), the ROI minimum
with invalid pixels ignored, the flags of out-of-range input, and the motion decoder.
:meth:`NavEncoder.encoder_config` is the MultiEncoder config an :class:`htm_core.HTMModel`
takes, and the records of :meth:`NavEncoder.record` are its inputs.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass
import math
import numbers

import numpy as np

from htm_core.encoders import (DepthBitEncoder, MultiEncoder, ScalarEncoder,
                               encoder_from_config)
from htm_core.sdr import as_sparse
from sensorimotor_common.rgbd import (BEARING_STEPS_DEG, BearingParams, NEAR_DISTANCE_M,
                                      roi_min_depth)

__all__ = ['CATEGORIES', 'PAPER_LAYOUT', 'NavEncodingConfig', 'NavEncoding', 'MotionDecoding',
           'NavEncoder']

CATEGORIES = ('background', 'open_door', 'closed_door', 'chair', 'cabinet')
"""Category numbers of the encoder (index = number), shared with the image classifier."""

_M_TO_CM = 100.0
_RAD_TO_DEG = 180.0 / math.pi
_VALUE_CACHE = 4096   # float values whose bits NavEncoder keeps (cleared when full)


@dataclass(frozen=True)
class NavEncodingConfig:
    """Sizes and thresholds of the eq. (13) encoder (defaults: Zhang et al. 2018, Results).

    Attributes
    ----------
    categories : tuple of str
        Category labels in code order (label k sets bits k .. k + category_active - 1).
    category_bits, category_active : int
        Width of the category field (16) and its active bits (3).
    depth_bits : int
        Width of the depth field (8).
    depth_bit : int
        Field index of the near bit (7, the least significant bit read MSB first).
    depth_threshold : float
        m; the near bit is set when the ROI minimum is below it (0.40 m).
    roi_size, roi_reference : (int, int)
        ROI width x height in pixels (64, 48) at the reference image size (640, 480); scaled
        by image width and height for other sizes.
    speed_bits, speed_active : int
        Width (256) and active bits (21, odd) of each speed field.
    speed_range : (float, float)
        Range of both speed fields, cm/s and deg/s ((-50, 50)); outside it values are clipped.
    range_bits, range_active : int
        Width (150; 0 = no range field, the paper-literal layout) and active bits (21, odd)
        of the range field, placed in the reserved bits after the rotational speed.  150
        rather than 200 bits leaves room for the wider bearing field; coarser still (80) let
        the closed loop stop at 0.52 m, the range there sharing most bits with 0.40 m.
    range_limits : (float, float)
        m; the range field covers [lo, hi] ((0.2, 4.0)); nearer or farther is clipped, a
        missing depth reads as ``hi``.
    range_log : bool
        Code log(depth) (True: equal ratios get equal bucket steps, so near distances resolve
        finely) or depth itself.
    category_echo_active : int
        Active bits of the category echo field (21; 0 = none), placed in the reserved bits
        after the range field: the category number again, one block of this many bits per
        category, blocks not overlapping (width ``len(categories) * category_echo_active``).
    near_echo_active : int
        Active bits of the near echo field (21; 0 = none), after the category echo: the depth
        bit again, as the first block of this many bits when far (or missing) and the second
        when near (width ``2 * near_echo_active``).
    near_echo_threshold : float
        m; the near echo's "near": the ROI minimum below it (0.45 m).  Not the depth bit's
        0.40 m: the demonstrations stop with the base 0.39-0.40 m from the face, right at the
        bit's threshold, so that from one run to the next the same stop reads near or far by
        a few millimetres and the 21 echo bits flip with it (seen in closed loop: the robot
        stopped at 0.401 m, read far and drove on into the closed door).  Measured on ten
        world seeds (4001-4010, default variation) no choice before had used: 0.40 completed
        0 routes (behaviours shown 7/2/0/0 of 10: open door, closed door, chair, cabinet),
        0.45 completed 1 (8/5/1/1); on the online rate's own seeds the two do not differ.
        The paper's depth bit keeps 0.40 m; the perception-driven operator
        (:class:`sim_bridge.corridor_demonstrator.CorridorOperator`) stops below this one.
        Both echoes are a documented deviation from eq. (13): the paper's 3 category bits and
        1 depth bit lie below Table 1's SP stimulus threshold (5 connected active synapses)
        and, beside 42 speed bits, cannot win columns, so the model could not tell a closed
        door from a chair; the echoes give perception as many bits as each speed.
    bearing_active : int
        Active bits of the landmark-bearing field (31, odd; 0 = none), after the near echo: one
        block of this many bits per bearing state (:meth:`bearing_state`), blocks not
        overlapping (width ``bearing_states * bearing_active``, 186 by default: bits
        833-1018).  31 rather than the speeds' 21: the demonstration steers only a few times
        (about six 5 deg/s corrections in 135 samples), and at 21 bits the bearing's columns
        were outvoted by the other fields' (in closed loop the robot did not steer back to the
        route when its bearing drifted 3-8 deg off; tuning seeds 1001-1010, default variation:
        through the open door in 8 of 10 runs at 21 bits, 10 at 31).  The bearing is that of
        the landmark ahead in the RGB-D frame
        (:func:`sensorimotor_common.rgbd.landmark_bearing`): with it the robot perceives its
        heading towards the next landmark and, while it turns, whether the next landmark has
        come into view, which the category, the near bit and the range do not tell.  A
        documented use of the reserved bits ("designed for the additional sensor
        information").
    bearing_thresholds : (float, float)
        deg; the bearing states' edges: within the first the landmark is straight ahead,
        between the two slightly off, beyond the second well off ((3, 8)).
    bearing : BearingParams
        How the landmark pixels are found (:class:`sensorimotor_common.rgbd.BearingParams`:
        the band searched, 5 % of the image height each side of the middle row; a coloured
        pixel from HSV saturation 0.35, as walls, floor and ceiling are nearly grey; a grey
        landmark pixel, the cabinet, blue above red by 4 % of a value of at least 40 %, as the
        beige walls and grey floor are warm or neutral; pixels nearer than 1 m ignored, what
        the robot is about to reach or has just reached; at least 0.2 % of the band's pixels;
        a landmark more than 20 deg off the optical axis counts as none in view).
    total_bits : int
        Width of the SDR (1024); the bits after the fields are reserved zeros.
    """

    # eq. (13): image category, depth bit (of the central ROI's minimum), the two speeds
    categories: tuple = CATEGORIES
    category_bits: int = 16
    category_active: int = 3
    depth_bits: int = 8
    depth_bit: int = 7
    depth_threshold: float = 0.40             # m: ROI minimum below it sets the depth bit
    roi_size: tuple = (64, 48)                # px at roi_reference
    roi_reference: tuple = (640, 480)         # px
    speed_bits: int = 256
    speed_active: int = 21
    speed_range: tuple = (-50.0, 50.0)        # cm/s and deg/s
    # in the reserved bits: the range, the two echoes, the landmark bearing
    range_bits: int = 150
    range_active: int = 21
    range_limits: tuple = (0.2, 4.0)          # m
    range_log: bool = True
    category_echo_active: int = 21
    near_echo_active: int = 21
    near_echo_threshold: float = NEAR_DISTANCE_M   # m
    bearing_active: int = 31
    bearing_thresholds: tuple = BEARING_STEPS_DEG  # deg
    bearing: BearingParams = BearingParams()
    total_bits: int = 1024

    def __post_init__(self):
        cats = tuple(self.categories)
        if not cats or len(set(cats)) != len(cats) or not all(isinstance(c, str) for c in cats):
            raise ValueError(f'categories must be distinct strings, got {self.categories!r}')
        object.__setattr__(self, 'categories', cats)
        for name in ('category_bits', 'category_active', 'depth_bits', 'speed_bits',
                     'speed_active', 'total_bits'):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, numbers.Integral) or v <= 0:
                raise ValueError(f'{name} must be a positive integer, got {v!r}')
        if self.category_active % 2 == 0 or self.speed_active % 2 == 0:
            raise ValueError('category_active and speed_active must be odd (scalar encoder '
                             f'centring), got {self.category_active}, {self.speed_active}')
        if len(cats) + self.category_active - 1 > self.category_bits:
            raise ValueError(f'{len(cats)} categories with {self.category_active} active bits '
                             f'need {len(cats) + self.category_active - 1} category bits, '
                             f'got {self.category_bits}')
        if self.category_bits - self.category_active < 1:
            raise ValueError('category_bits must exceed category_active')
        if not 0 <= int(self.depth_bit) < self.depth_bits:
            raise ValueError(f'depth_bit must be in [0, {self.depth_bits}), got '
                             f'{self.depth_bit}')
        t = self.near_echo_threshold
        if isinstance(t, bool) or not isinstance(t, numbers.Real) or \
                not (math.isfinite(t) and t > 0):
            raise ValueError(f'near_echo_threshold must be a positive number of metres, got '
                             f'{t!r}')
        object.__setattr__(self, 'near_echo_threshold', float(t))
        if not (math.isfinite(self.depth_threshold) and self.depth_threshold > 0):
            raise ValueError(f'depth_threshold must be a positive number of metres, got '
                             f'{self.depth_threshold!r}')
        for name in ('roi_size', 'roi_reference'):
            pair = tuple(int(x) for x in getattr(self, name))
            if len(pair) != 2 or min(pair) <= 0:
                raise ValueError(f'{name} must be (width, height) > 0, got '
                                 f'{getattr(self, name)!r}')
            object.__setattr__(self, name, pair)
        if self.roi_size[0] > self.roi_reference[0] or self.roi_size[1] > self.roi_reference[1]:
            raise ValueError(f'roi_size {self.roi_size} exceeds roi_reference '
                             f'{self.roi_reference}')
        lo, hi = (float(x) for x in self.speed_range)
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise ValueError(f'speed_range must be finite (lo, hi) with lo < hi, got '
                             f'{self.speed_range!r}')
        object.__setattr__(self, 'speed_range', (lo, hi))
        if self.speed_bits <= self.speed_active:
            raise ValueError('speed_bits must exceed speed_active')
        for name in ('range_bits', 'range_active', 'category_echo_active', 'near_echo_active',
                     'bearing_active'):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, numbers.Integral) or v < 0:
                raise ValueError(f'{name} must be a non-negative integer, got {v!r}')
        if self.range_bits:
            if self.range_active % 2 == 0 or self.range_bits <= self.range_active:
                raise ValueError(f'range_active must be odd and below range_bits, got '
                                 f'{self.range_active}, {self.range_bits}')
            lo, hi = (float(x) for x in self.range_limits)
            if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo < hi):
                raise ValueError(f'range_limits must be finite metres 0 < lo < hi, got '
                                 f'{self.range_limits!r}')
            object.__setattr__(self, 'range_limits', (lo, hi))
        object.__setattr__(self, 'range_log', bool(self.range_log))
        try:
            th = tuple(float(x) for x in self.bearing_thresholds)
        except (TypeError, ValueError):
            th = ()
        if not th or not all(math.isfinite(x) and x > 0 for x in th) or \
                any(b <= a for a, b in zip(th, th[1:])):
            raise ValueError(f'bearing_thresholds must be increasing positive degrees, got '
                             f'{self.bearing_thresholds!r}')
        object.__setattr__(self, 'bearing_thresholds', th)
        if isinstance(self.bearing, dict):          # from a saved model's JSON
            object.__setattr__(self, 'bearing', BearingParams(**self.bearing))
        if not isinstance(self.bearing, BearingParams):
            raise ValueError(f'bearing must be BearingParams, got {self.bearing!r}')
        if self.bearing.limit < th[-1]:
            raise ValueError(f'bearing limit {self.bearing.limit} deg is below the last '
                             f'bearing threshold {th[-1]} deg')
        if self.fields_width > self.total_bits:
            raise ValueError(f'total_bits {self.total_bits} smaller than the fields '
                             f'({self.fields_width} bits)')

    @property
    def category_echo_bits(self) -> int:
        """Width of the category echo field (105 by default, 0 without it)."""
        return len(self.categories) * self.category_echo_active

    @property
    def near_echo_bits(self) -> int:
        """Width of the near echo field (42 by default, 0 without it)."""
        return 2 * self.near_echo_active

    @property
    def bearing_states(self) -> int:
        """Number of bearing codes: one per interval between the signed thresholds, and
        none in view (6 by default)."""
        return 2 * len(self.bearing_thresholds) + 2

    @property
    def bearing_bits(self) -> int:
        """Width of the bearing field (126 by default, 0 without it)."""
        return self.bearing_states * self.bearing_active if self.bearing_active else 0

    def bearing_state(self, bearing_deg) -> int:
        """Code of a landmark bearing in deg (left positive): 0 = right beyond the largest
        threshold (up to ``bearing.limit``) ... ``2 * len(thresholds)`` = left beyond it;
        ``bearing_states - 1`` = none in view (NaN, None or beyond the limit)."""
        if bearing_deg is None or not abs(float(bearing_deg)) <= self.bearing.limit:
            return self.bearing_states - 1
        edges = [-t for t in reversed(self.bearing_thresholds)] + list(self.bearing_thresholds)
        return int(np.searchsorted(np.asarray(edges), float(bearing_deg), side='right'))

    def bearing_of_state(self, state: int) -> float:
        """A bearing in deg that :meth:`bearing_state` maps to ``state`` (the middle of its
        interval, the limit's side for the outer ones; NaN for none in view)."""
        k = int(state)
        if not 0 <= k < self.bearing_states - 1:
            return math.nan
        edges = ([-self.bearing.limit] + [-t for t in reversed(self.bearing_thresholds)]
                 + list(self.bearing_thresholds) + [self.bearing.limit])
        return 0.5 * (edges[k] + edges[k + 1])

    @property
    def fields_width(self) -> int:
        """Bits used by the fields (1019 by default, 536 in the paper-literal layout)."""
        return (self.category_bits + self.depth_bits + 2 * self.speed_bits + self.range_bits
                + self.category_echo_bits + self.near_echo_bits + self.bearing_bits)

    @property
    def offsets(self) -> dict:
        """First bit of each field: category 0, depth 16, tran 24, rot 280, then the optional
        fields in the reserved bits, each only when present: range 536, category_echo 686,
        near_echo 791, bearing 833; reserved 1019 (536 in the paper-literal layout)."""
        c, d, s = self.category_bits, self.depth_bits, self.speed_bits
        out = {'category': 0, 'depth': c, 'tran': c + d, 'rot': c + d + s}
        at = c + d + 2 * s
        for name, width in (('range', self.range_bits),
                            ('category_echo', self.category_echo_bits),
                            ('near_echo', self.near_echo_bits),
                            ('bearing', self.bearing_bits)):
            if width:
                out[name] = at
                at += width
        out['reserved'] = at
        return out

    def range_value(self, min_depth_m: float) -> float:
        """The range field's input (log cm or cm) of an ROI minimum in m (NaN = missing)."""
        lo, hi = self.range_limits
        d = hi if math.isnan(min_depth_m) else min(max(float(min_depth_m), lo), hi)
        return math.log(d * _M_TO_CM) if self.range_log else d * _M_TO_CM

    def to_dict(self) -> dict:
        """JSON-able form (tuples as lists)."""
        return {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(self).items()}


PAPER_LAYOUT = NavEncodingConfig(range_bits=0, category_echo_active=0, near_echo_active=0,
                                 bearing_active=0)
"""The Nav-HTM paper's eq. (13) literally: no range field, no echoes, no bearing, every
reserved bit zero."""



@dataclass(frozen=True)
class NavEncoding:
    """One encoded sample and what happened to its inputs.

    indices : ndarray of int32, sorted active bits of the ``total_bits`` SDR.
    record : dict, the MultiEncoder record (category number, depth cm, tran cm/s, rot deg/s,
        and with the range field its input, see :meth:`NavEncodingConfig.range_value`).
    min_depth : float, m, ROI minimum (NaN when no valid pixel).
    near : bool, the depth bit is set.
    depth_missing : bool, the ROI had no valid pixel (the near bit is then off).
    v_clipped, w_clipped : bool, the speed was outside ``speed_range`` and clipped.
    bearing_deg : float, the landmark bearing given (deg; NaN = none in view).
    """

    indices: np.ndarray
    record: dict
    min_depth: float
    near: bool
    depth_missing: bool
    v_clipped: bool
    w_clipped: bool
    bearing_deg: float = math.nan


@dataclass(frozen=True)
class MotionDecoding:
    """Motion read back from an SDR (the centre of the best-matching bucket of each field).

    v : float, m/s (NaN when the field has no active bit).  w : float, rad/s (likewise).
    v_match, w_match : float, share of the field's active run found (1.0 = the full run).
    """

    v: float
    w: float
    v_match: float
    w_match: float


def _finite_real(value, what: str) -> float:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (numbers.Real, np.number)):
        raise ValueError(f'{what} must be a real number, got {type(value).__name__} {value!r}')
    x = float(value)
    if not math.isfinite(x):
        raise ValueError(f'{what} must be finite, got {x}')
    return x


class NavEncoder:
    """The Nav-HTM paper's eq. (13) on top of :mod:`htm_core.encoders`.

    Parameters
    ----------
    config : NavEncodingConfig, optional

    Examples
    --------
    >>> enc = NavEncoder()
    >>> bits = enc.encode(1, 2.0, 0.2, 0.0)          # open door, far, 20 cm/s straight on
    >>> bits[:3].tolist()
    [1, 2, 3]
    """

    def __init__(self, config: NavEncodingConfig | None = None):
        self.config = NavEncodingConfig() if config is None else config
        if not isinstance(self.config, NavEncodingConfig):
            raise ValueError(f'config must be a NavEncodingConfig, got '
                             f'{type(self.config).__name__}')
        self.multi = encoder_from_config(self.encoder_config())
        assert isinstance(self.multi, MultiEncoder)
        self.width = self.multi.width
        self._speed = self.multi.field('tran')
        # (field, bucket) -> its active bits at the field's offset: every field of this
        # layout (ScalarEncoder, DepthBitEncoder) encodes a value as the bits of its bucket,
        # so a record's bits are the concatenation of its buckets' (what MultiEncoder.encode
        # gives, without building each field's bits again; a few hundred entries at most)
        self._fields = [(name, enc, self.multi.offsets[name]) for name, enc in self.multi.fields]
        assert all(type(enc) in (ScalarEncoder, DepthBitEncoder) for _, enc, _ in self._fields)
        self._bucket_bits = {}
        self._value_bits = {}     # (field, float value) -> the same arrays (bounded)

    # ---- configuration ----------------------------------------------------------------------
    def encoder_config(self) -> dict:
        """The :class:`htm_core.encoders.MultiEncoder` config (fields category, depth, tran,
        rot in encoder units: category number, cm, cm/s, deg/s; and range, log cm or cm).
        With :data:`PAPER_LAYOUT` it equals :func:`htm_core.params.nav_htm_encoder_config`."""
        c = self.config
        lo, hi = c.speed_range
        speed = {'type': 'ScalarEncoder', 'w': c.speed_active, 'minval': lo, 'maxval': hi,
                 'n': c.speed_bits, 'radius': 0.0, 'resolution': 0.0, 'periodic': False,
                 'clip_input': True, 'name': ''}
        fields = [
            ['category', {'type': 'ScalarEncoder', 'w': c.category_active, 'minval': 0.0,
                          'maxval': float(c.category_bits - c.category_active),
                          'n': c.category_bits, 'radius': 0.0, 'resolution': 0.0,
                          'periodic': False, 'clip_input': False, 'name': 'category'}],
            ['depth', {'type': 'DepthBitEncoder', 'n': c.depth_bits,
                       'threshold': c.depth_threshold * _M_TO_CM, 'bit': int(c.depth_bit),
                       'name': 'depth'}],
            ['tran', dict(speed, name='tran')],
            ['rot', dict(speed, name='rot')],
        ]
        if c.range_bits:
            lo, hi = (c.range_value(x) for x in c.range_limits)
            fields.append(['range', {'type': 'ScalarEncoder', 'w': c.range_active,
                                     'minval': lo, 'maxval': hi, 'n': c.range_bits,
                                     'radius': 0.0, 'resolution': 0.0, 'periodic': False,
                                     'clip_input': True, 'name': 'range'}])
        if c.category_echo_active:
            # one bucket per category step: category k sets bits k*w .. k*w + w - 1
            n_cat = len(c.categories)
            fields.append(['category_echo', {
                'type': 'ScalarEncoder', 'w': c.category_echo_active, 'minval': 0.0,
                'maxval': float(max(1, n_cat - 1)), 'n': c.category_echo_bits,
                'radius': 0.0, 'resolution': 0.0, 'periodic': False, 'clip_input': False,
                'name': 'category_echo'}])
        if c.near_echo_active:
            fields.append(['near_echo', {
                'type': 'ScalarEncoder', 'w': c.near_echo_active, 'minval': 0.0,
                'maxval': 1.0, 'n': c.near_echo_bits, 'radius': 0.0, 'resolution': 0.0,
                'periodic': False, 'clip_input': False, 'name': 'near_echo'}])
        if c.bearing_active:
            fields.append(['bearing', {
                'type': 'ScalarEncoder', 'w': c.bearing_active, 'minval': 0.0,
                'maxval': float(c.bearing_states - 1), 'n': c.bearing_bits, 'radius': 0.0,
                'resolution': 0.0, 'periodic': False, 'clip_input': False,
                'name': 'bearing'}])
        return {'type': 'MultiEncoder', 'width': c.total_bits, 'fields': fields}

    @property
    def speed_resolution(self) -> tuple:
        """Bucket width of the speed fields in SI units: (m/s, rad/s)."""
        r = self._speed.resolution
        return r / _M_TO_CM, r / _RAD_TO_DEG

    def category_index(self, category) -> int:
        """Category number of a label or a number; unknown ones raise ValueError."""
        cats = self.config.categories
        if isinstance(category, str):
            if category not in cats:
                raise ValueError(f'unknown category {category!r}: expected one of {cats}')
            return cats.index(category)
        if isinstance(category, (bool, np.bool_)) or not isinstance(category,
                                                                    (numbers.Integral,)):
            raise ValueError(f'category must be a label or an integer index, got {category!r}')
        k = int(category)
        if not 0 <= k < len(cats):
            raise ValueError(f'category index {k} out of range 0..{len(cats) - 1} ({cats})')
        return k

    # ---- encoding ---------------------------------------------------------------------------
    def min_depth(self, depth_image_or_min_depth) -> float:
        """ROI minimum in m of a depth image, or a given minimum depth (NaN = missing)."""
        d = depth_image_or_min_depth
        if isinstance(d, np.ndarray) and d.ndim == 2:
            return roi_min_depth(d, self.config.roi_size, self.config.roi_reference)
        if isinstance(d, np.ndarray) and d.ndim != 0:
            raise ValueError(f'depth must be a 2-D image or a scalar minimum depth, got shape '
                             f'{d.shape}')
        if isinstance(d, (bool, np.bool_)) or not isinstance(d, (numbers.Real, np.number,
                                                                 np.ndarray)):
            raise ValueError(f'depth must be a 2-D image or a number of metres, got '
                             f'{type(d).__name__}')
        x = float(d)
        if math.isnan(x) or x <= 0:
            return float('nan')
        return x

    def record(self, category, depth_image_or_min_depth, v_mps, w_radps,
               bearing_deg=math.nan) -> dict:
        """The MultiEncoder record of one sample (see :meth:`encode_detailed`)."""
        return self.encode_detailed(category, depth_image_or_min_depth, v_mps, w_radps,
                                    bearing_deg).record

    def encode_detailed(self, category, depth_image_or_min_depth, v_mps,
                        w_radps, bearing_deg=math.nan) -> NavEncoding:
        """Encode one sample and report clipping and missing depth.

        Parameters
        ----------
        category : int or str
            Category number (index into ``config.categories``) or label.
        depth_image_or_min_depth : ndarray (H, W) or float
            Depth image (float m or uint16 mm, see
            :func:`sensorimotor_common.rgbd.roi_min_depth`) or the ROI minimum in m; NaN (or an
            ROI with no valid pixel) = missing: near bit off, flag set.
        v_mps, w_radps : float
            Translational speed in m/s (forward positive) and rotational speed in rad/s (left
            positive); converted to cm/s and deg/s, clipped to ``speed_range`` (flagged).
        bearing_deg : float, optional
            Landmark bearing in deg, left positive
            (:func:`sensorimotor_common.rgbd.landmark_bearing`); NaN or None = none in view.
            Only the bearing field reads it.

        Raises
        ------
        ValueError
            Unknown category, a depth that is not an image or number, non-finite speeds.
        """
        k = self.category_index(category)
        dmin = self.min_depth(depth_image_or_min_depth)
        missing = math.isnan(dmin)
        v_cm = _finite_real(v_mps, 'translational speed (m/s)') * _M_TO_CM
        w_deg = _finite_real(w_radps, 'rotational speed (rad/s)') * _RAD_TO_DEG
        lo, hi = self.config.speed_range
        rec = {'category': k, 'depth': math.inf if missing else dmin * _M_TO_CM,
               'tran': v_cm, 'rot': w_deg}
        if self.config.range_bits:
            rec['range'] = self.config.range_value(dmin)
        near = (not missing) and dmin < self.config.depth_threshold
        if self.config.category_echo_active:
            rec['category_echo'] = float(k)
        if self.config.near_echo_active:
            echo = (not missing) and dmin < self.config.near_echo_threshold
            rec['near_echo'] = 1.0 if echo else 0.0
        if self.config.bearing_active:
            b = bearing_deg
            if b is not None and (isinstance(b, (bool, np.bool_)) or
                                  not isinstance(b, (numbers.Real, np.number))):
                raise ValueError(f'bearing must be a number of degrees or None, got {b!r}')
            rec['bearing'] = float(self.config.bearing_state(b))
        idx = self.encode_record(rec)
        return NavEncoding(indices=idx, record=rec, min_depth=dmin, near=near,
                           depth_missing=missing, v_clipped=not lo <= v_cm <= hi,
                           w_clipped=not lo <= w_deg <= hi,
                           bearing_deg=math.nan if bearing_deg is None else float(bearing_deg))

    def encode_record(self, record: dict) -> np.ndarray:
        """Sorted int32 active bits of a MultiEncoder record (:meth:`record`): equal to
        ``self.multi.encode(record)``, from a cache of each field's bits per bucket."""
        parts = []
        cache, by_value = self._bucket_bits, self._value_bits
        for name, enc, offset in self._fields:
            value = record[name]
            # a float seen before: its bits (the same value always falls in the same bucket)
            bits = by_value.get((name, value)) if type(value) is float else None
            if bits is None:
                try:
                    key = (name, enc.bucket_index(value))
                except ValueError as exc:
                    raise ValueError(f'field {name!r}: {exc}') from None
                bits = cache.get(key)
                if bits is None:
                    bits = cache[key] = (enc.encode(value) + offset).astype(np.int32)
                    bits.flags.writeable = False
                if type(value) is float:
                    if len(by_value) >= _VALUE_CACHE:
                        by_value.clear()
                    by_value[(name, value)] = bits
            parts.append(bits)
        return np.concatenate(parts)

    def encode(self, category, depth_image_or_min_depth, v_mps, w_radps,
               bearing_deg=math.nan) -> np.ndarray:
        """Sorted int32 active bits of the ``total_bits`` SDR of one sample (eq. 13).

        Same inputs as :meth:`encode_detailed`; out-of-range speeds are clipped and a missing
        depth leaves the near bit off without saying so: use :meth:`encode_detailed` for that.
        """
        return self.encode_detailed(category, depth_image_or_min_depth, v_mps, w_radps,
                                    bearing_deg).indices

    # ---- decoding ---------------------------------------------------------------------------
    def _as_indices(self, sdr) -> np.ndarray:
        arr = np.asarray(getattr(sdr, 'sparse', sdr))
        if arr.ndim == 1 and (arr.dtype == np.bool_ or (
                arr.size == self.width and arr.dtype.kind in 'iuf'
                and bool(np.all((arr == 0) | (arr == 1))))):
            if arr.size != self.width:
                raise ValueError(f'dense SDR must have {self.width} bits, got {arr.size}')
            return np.flatnonzero(arr).astype(np.int32)      # a dense 0/1 vector
        return as_sparse(arr, self.width)

    def split(self, sdr) -> dict:
        """Active bits per field relative to its offset (category, depth, tran, rot)."""
        return self.multi.split(self._as_indices(sdr))

    def decode_motion(self, sdr) -> MotionDecoding:
        """(v m/s, w rad/s) of the motion fields of an SDR: the centre of the bucket whose
        run overlaps each field's active bits most (ties: the middle of the first tied run).

        Parameters
        ----------
        sdr : array_like
            Sorted or unsorted active bit indices of a ``total_bits`` SDR, an
            :class:`htm_core.sdr.SDR`, a dense uint8/bool vector of ``total_bits``; e.g. the
            encoding of a sample, or input bits predicted for the next sample.  A dense
            float vector of ``total_bits`` non-negative scores (e.g. a reconstruction of
            predicted columns onto the input bits) picks the run of the largest score sum.

        Returns
        -------
        MotionDecoding
            ``v_match`` / ``w_match``: for bits, the share of the chosen run that is active;
            for scores, the run's score sum over ``w`` times the field's largest score.
        """
        arr = np.asarray(getattr(sdr, 'sparse', sdr))
        if arr.ndim == 1 and arr.dtype.kind == 'f' and arr.size == self.width \
                and not np.all((arr == 0) | (arr == 1)):
            return self._decode_motion_scores(arr)
        parts = self.split(sdr)
        w = self._speed.w
        out = []
        for name, to_si in (('tran', _M_TO_CM), ('rot', _RAD_TO_DEG)):
            bits = parts[name]
            if bits.size == 0:
                out += [float('nan'), 0.0]
                continue
            value = self.multi.field(name).decode(bits)
            first = self.multi.field(name).bucket_index(value)
            found = np.count_nonzero((bits >= first) & (bits < first + w))
            out += [value / to_si, float(found) / w]
        return MotionDecoding(v=out[0], w=out[2], v_match=out[1], w_match=out[3])

    def _decode_motion_scores(self, scores: np.ndarray) -> MotionDecoding:
        if not np.all(np.isfinite(scores)) or np.any(scores < 0):
            raise ValueError('motion scores must be finite and non-negative')
        w = self._speed.w
        out = []
        for name, to_si in (('tran', _M_TO_CM), ('rot', _RAD_TO_DEG)):
            enc = self.multi.field(name)
            field = scores[self.multi.field_slice(name)].astype(np.float64)
            top = field.max()
            if top <= 0:
                out += [float('nan'), 0.0]
                continue
            runs = np.convolve(field, np.ones(w), 'valid')       # one sum per bucket
            best = np.flatnonzero(runs >= runs.max() * (1 - 1e-12))
            first_tied = best[: np.argmax(np.diff(np.append(best, best[-1] + 2)) != 1) + 1]
            k = int(first_tied[(first_tied.size - 1) // 2])
            out += [enc.bucket_value(k) / to_si, float(runs[k] / (w * top))]
        return MotionDecoding(v=out[0], w=out[2], v_match=out[1], w_match=out[3])

    def decode_category(self, sdr) -> int:
        """Category number of the category field (-1 when the field has no active bit)."""
        bits = self.split(sdr)['category']
        if bits.size == 0:
            return -1
        k = int(round(self.multi.field('category').decode(bits)))
        return k if k < len(self.config.categories) else -1

    def decode_bearing(self, sdr) -> float:
        """A bearing in deg of the bearing state an SDR carries
        (:meth:`NavEncodingConfig.bearing_of_state`); NaN without the field, without active
        bits or for none in view.  The Nav-HTM node reads the bearing of a record so."""
        if not self.config.bearing_active:
            return math.nan
        bits = self.split(sdr).get('bearing')
        if bits is None or bits.size == 0:
            return math.nan
        state = int(np.bincount(np.asarray(bits) // self.config.bearing_active).argmax())
        return self.config.bearing_of_state(state)

    def decode_near(self, sdr) -> bool:
        """The depth bit of an SDR (an obstacle nearer than ``depth_threshold`` in the ROI)."""
        return bool(self.multi.field('depth').decode(self.split(sdr)['depth']))
