"""Landmark vision of the docking predictor (paper section 3.1, eq. 1).

Pipeline for one RGB frame (QVGA, uint8):

1. Per-colour maps: ``blue = B - max(R, G)`` and ``yellow = min(R, G) - B`` (saturating at 0),
   each smoothed by a 2D Gaussian filter (the paper's "2D Gaussian Fourier filters in RGB
   channels") inside the bounding box of the coloured pixels.  Colour differences are unchanged
   when lighting scales all channels together.
2. Hough circle detection (``cv2.HoughCircles``, gradient method) on the thresholded blue map
   within a radius range [35]; the concentric ring edges vote for the circle centre.  (Weak
   colour such as noise is cut by the threshold, so it gives no edges and costs no time.)
3. Each candidate is verified and refined: the yellow disc must sit at its centre, the blue ring
   around it and the white gap between them; the centre is refined to sub-pixel precision as the
   weighted centroid of the (thresholded) blue and yellow maps, then of the yellow disc alone
   (smaller perspective bias), the outer radius estimated from the blue ring's area.  Circles
   touching the image border (partial views) are rejected.  The refinement runs in a numba
   kernel (:func:`_refine_kernel`), tested against the numpy reference
   :func:`_refine_reference`.
4. Exactly four verified circles must form a plausible perspective view of the square (ordered
   top-left, top-right, bottom-left, bottom-right; similar radii; edges in proportion to the radii;
   opposite edges of similar length).  Otherwise the result is *not seen*: the detector never
   returns identities from an inconsistent set of centres.

The identities of eq. 1 (as printed: ``I1 = (d_l + d_r) / 2``, ``I2 = (d_l - d_r) / I1``,
``I3 = sum_x pix_x``), with ``d_l`` and ``d_r`` the image lengths of the landmark's left and right
vertical edges (distance between the top and bottom circle centres on each side, Fig. 2):

* ``I1`` proximity, px: the mean vertical edge length, ``~ fy * 0.12 m / depth``; it grows as the
  robot approaches (about 22 px at 1.5 m, 140 px at 0.22 m).
* ``I2`` angle, dimensionless: the perspective asymmetry ``(d_l - d_r) / I1``.  For a pinhole
  camera ``d_l / d_r = Z_r / Z_l`` (depths of the two edges), so ``I2 ~ -0.12 m * sin(psi) / Z``
  with ``psi`` the robot's heading relative to the shelf normal; while the robot faces the
  landmark ``psi`` equals its position angle ``atan2(y, x)``, which is what the paper says ``I2``
  correlates with.  Negative when the robot stands to the right of the shelf normal (``y > 0``)
  facing the landmark; about -0.28 .. 0.26 in the docking world (approach to stopping area).
* ``I3`` orientation, px: the sum of the x coordinates of the four centres, measured from the
  principal point (so 0 = landmark straight ahead, positive = landmark right of the image centre,
  i.e. the robot is turned to the left of the direction to the landmark); at most +-4 * 160 px,
  about +-340 px in the docking world.
  The paper sums raw pixel columns; ours differs by the constant 4 * cx, which eq. 2 removes.

Another reading one meets swaps I2 and I3 (bearing as I2, edge ratio as I3); eq. 1 and the
sentence after it are unambiguous, so the paper's order is kept.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from itertools import combinations
import math

import cv2
from numba import njit
import numpy as np

from docking_predictor import params as P
from docking_predictor.params import LandmarkParams

# Ratios of the landmark's radii to the outer ring radius (contract in params).
_INNER = P.LANDMARK_RING_INNER_RADIUS / P.LANDMARK_RING_OUTER_RADIUS      # 0.714
_DISC = P.LANDMARK_DISC_RADIUS / P.LANDMARK_RING_OUTER_RADIUS             # 0.429
_RING_MID = 0.5 * (1.0 + _INNER)                                          # 0.857
_GAP_MID = 0.5 * (_DISC + _INNER)                                         # 0.571
_RING_AREA = math.pi * (1.0 - _INNER ** 2)                                # per r_outer^2
_N_SAMPLES = 16
_ANGLES = np.linspace(0.0, 2 * math.pi, _N_SAMPLES, endpoint=False)
_COS, _SIN = np.cos(_ANGLES), np.sin(_ANGLES)


@dataclass(frozen=True)
class LandmarkObservation:
    """Result of :meth:`LandmarkDetector.detect` for one frame.

    Attributes
    ----------
    seen : True when all four circles were found consistently.
    identities : (3,) float64, (I1 px, I2 dimensionless, I3 px) of eq. 1; NaN when not seen.
    centres : (4, 2) float64, (column, row) px of TL, TR, BL, BR; NaN when not seen.
    radii : (4,) float64, outer ring radii, px; NaN when not seen.
    reason : why the landmark was not seen ('' when seen).
    n_circles : number of verified circles in the frame.
    """

    seen: bool
    identities: np.ndarray = field(default_factory=lambda: np.full(3, np.nan))
    centres: np.ndarray = field(default_factory=lambda: np.full((4, 2), np.nan))
    radii: np.ndarray = field(default_factory=lambda: np.full(4, np.nan))
    reason: str = ''
    n_circles: int = 0


def identities_from_centres(centres: np.ndarray,
                            cx: float = P.LANDMARK_CAMERA_CX) -> np.ndarray:
    """Eq. 1 from the four centres (TL, TR, BL, BR), (4, 2) px -> (I1, I2, I3)."""
    c = np.asarray(centres, dtype=np.float64)
    if c.shape != (4, 2) or not np.all(np.isfinite(c)):
        raise ValueError(f'centres must be a finite (4, 2) array, got shape {c.shape}')
    d_l = math.hypot(*(c[2] - c[0]))
    d_r = math.hypot(*(c[3] - c[1]))
    i1 = 0.5 * (d_l + d_r)
    if i1 <= 0:
        raise ValueError('degenerate landmark: zero edge length')
    return np.array([i1, (d_l - d_r) / i1, float(np.sum(c[:, 0] - cx))])


def colour_maps(rgb: np.ndarray, sigma: float) -> tuple[np.ndarray, np.ndarray]:
    """Gaussian-filtered blue and yellow excess maps, each (H, W) uint8.

    ``blue = B - max(R, G)``, ``yellow = min(R, G) - B``, both saturating at 0, then a 2D Gaussian
    filter of standard deviation ``sigma`` px (section 3.1).
    """
    r, g, b = cv2.split(rgb)
    blue = cv2.subtract(b, cv2.max(r, g))
    yellow = cv2.subtract(cv2.min(r, g), b)
    if sigma > 0:
        blue = cv2.GaussianBlur(blue, (0, 0), sigma)
        yellow = cv2.GaussianBlur(yellow, (0, 0), sigma)
    return blue, yellow


_REFINE_FAILURES = {1: 'window outside the image', 2: 'no colour', 3: 'no yellow disc'}


@njit(cache=True)
def _refine_kernel(blue, yellow, thr, u, v, r):
    """Sub-pixel centre, outer radius and yellow area of one circle candidate.

    ``blue``, ``yellow`` : (H, W) uint8 filtered colour maps; ``thr`` colour threshold; (u, v, r)
    the Hough candidate, px.  Two passes of the weighted centroid of the thresholded blue and
    yellow maps within a disc of ``reach`` px (the first one wide enough for a Hough lock on the
    inner ring edge), the outer radius from the blue ring's area, then the centroid of the yellow
    disc alone.  Returns (status, u, v, r_outer, yellow_area); status 0 = ok, else a key of
    ``_REFINE_FAILURES``.  Same arithmetic as :func:`_refine_reference`.
    """
    h, w = blue.shape
    reach = 1.2 * r / _INNER
    x0 = y0 = x1 = y1 = 0
    for _ in range(2):
        half = int(math.ceil(reach)) + 1
        x0, x1 = max(0, int(u) - half), min(w, int(u) + half + 1)
        y0, y1 = max(0, int(v) - half), min(h, int(v) + half + 1)
        if x1 - x0 < 3 or y1 - y0 < 3:
            return 1, u, v, r, 0.0
        r2 = reach * reach
        mass = 0.0
        mx = 0.0
        my = 0.0
        area_b = 0
        for yy in range(y0, y1):
            for xx in range(x0, x1):
                if (xx - u) ** 2 + (yy - v) ** 2 <= r2:
                    b = int(blue[yy, xx])
                    wgt = max(b - thr, 0) + max(int(yellow[yy, xx]) - thr, 0)
                    mass += wgt
                    mx += wgt * xx
                    my += wgt * yy
                    if b > thr:
                        area_b += 1
        if mass <= 0:
            return 2, u, v, r, 0.0
        u_new = mx / mass
        v_new = my / mass
        area_y = 0
        for yy in range(y0, y1):
            for xx in range(x0, x1):
                if (xx - u) ** 2 + (yy - v) ** 2 <= r2 and yellow[yy, xx] > thr:
                    area_y += 1
        u, v = u_new, v_new
        r = math.sqrt(max(float(area_b), 1.0) / _RING_AREA)
        reach = 1.3 * r + 1.0
    disc2 = (0.75 * r + 1.0) ** 2
    mass = 0.0
    mx = 0.0
    my = 0.0
    for yy in range(y0, y1):
        for xx in range(x0, x1):
            if (xx - u) ** 2 + (yy - v) ** 2 <= disc2:
                wgt = max(int(yellow[yy, xx]) - thr, 0)
                mass += wgt
                mx += wgt * xx
                my += wgt * yy
    if mass <= 0:
        return 3, u, v, r, float(area_y)
    return 0, mx / mass, my / mass, r, float(area_y)


def _refine_reference(blue, yellow, thr, u, v, r):
    """Plain numpy version of :func:`_refine_kernel` (the reference it is tested against)."""
    h, w = blue.shape
    wb = np.maximum(blue.astype(np.int64) - thr, 0).astype(np.float64)
    wy = np.maximum(yellow.astype(np.int64) - thr, 0).astype(np.float64)
    reach = 1.2 * r / _INNER
    for _ in range(2):
        half = int(math.ceil(reach)) + 1
        x0, x1 = max(0, int(u) - half), min(w, int(u) + half + 1)
        y0, y1 = max(0, int(v) - half), min(h, int(v) + half + 1)
        if x1 - x0 < 3 or y1 - y0 < 3:
            return 1, u, v, r, 0.0
        xx = np.arange(x0, x1, dtype=np.float64)[None, :]
        yy = np.arange(y0, y1, dtype=np.float64)[:, None]
        inside = (xx - u) ** 2 + (yy - v) ** 2 <= reach ** 2
        wgt = (wb[y0:y1, x0:x1] + wy[y0:y1, x0:x1]) * inside
        mass = float(wgt.sum())
        if mass <= 0:
            return 2, u, v, r, 0.0
        area_b = int(np.count_nonzero((blue[y0:y1, x0:x1] > thr) & inside))
        area_y = int(np.count_nonzero((yellow[y0:y1, x0:x1] > thr) & inside))
        u, v = float((wgt * xx).sum()) / mass, float((wgt * yy).sum()) / mass
        r = math.sqrt(max(float(area_b), 1.0) / _RING_AREA)
        reach = 1.3 * r + 1.0
    xx = np.arange(x0, x1, dtype=np.float64)[None, :]
    yy = np.arange(y0, y1, dtype=np.float64)[:, None]
    disc = (xx - u) ** 2 + (yy - v) ** 2 <= (0.75 * r + 1.0) ** 2
    wgt = wy[y0:y1, x0:x1] * disc
    mass = float(wgt.sum())
    if mass <= 0:
        return 3, u, v, r, float(area_y)
    return 0, float((wgt * xx).sum()) / mass, float((wgt * yy).sum()) / mass, r, float(area_y)


class LandmarkDetector:
    """Find the four-circle landmark and compute the identities of eq. 1.

    Parameters
    ----------
    params : detector settings.
    encoding : 'rgb8' or 'bgr8', channel order of the frames passed to :meth:`detect`.
    cx : principal point column, px (pixel-index coordinates).
    use_kernel : refine circle candidates with the numba kernel (False: the numpy reference).
    """

    def __init__(self, params: LandmarkParams = LandmarkParams(), encoding: str = 'rgb8',
                 cx: float = P.LANDMARK_CAMERA_CX, use_kernel: bool = True):
        if encoding not in ('rgb8', 'bgr8'):
            raise ValueError(f"encoding must be 'rgb8' or 'bgr8', got {encoding!r}")
        if not 0 < params.min_radius < params.max_radius:
            raise ValueError('need 0 < min_radius < max_radius')
        self.params = params
        self.encoding = encoding
        self.cx = float(cx)
        self.use_kernel = bool(use_kernel)
        self.last_rejected: list = []

    def detect(self, image: np.ndarray) -> LandmarkObservation:
        """Detect the landmark in one frame, (H, W, 3) uint8 -> :class:`LandmarkObservation`.

        Raises ValueError on a wrong shape or dtype; an image without a consistent landmark gives
        ``seen=False``.
        """
        img = np.asarray(image)
        if img.ndim != 3 or img.shape[2] != 3 or img.dtype != np.uint8:
            raise ValueError(f'expected an (H, W, 3) uint8 image, got {img.shape} {img.dtype}')
        if img.shape[0] < 16 or img.shape[1] < 16:
            raise ValueError(f'image too small: {img.shape[1]}x{img.shape[0]}')
        if self.encoding == 'bgr8':
            img = img[:, :, ::-1]
        circles, rejected = self.find_circles(np.ascontiguousarray(img))
        self.last_rejected = rejected
        return self._assemble(circles, img.shape[1], img.shape[0])

    def find_circles(self, rgb: np.ndarray) -> tuple[list, list]:
        """Verified circles ``[(u, v, r_outer), ...]`` and ``[(u, v, r, reason), ...]`` rejected.

        ``rgb`` is a contiguous (H, W, 3) uint8 RGB frame; (u, v) are px, pixel-index coordinates.
        """
        p = self.params
        blue, yellow, (x0, y0) = self._roi_maps(rgb)
        if blue is None:
            return [], []
        # Hough on the thresholded map: weak colour (noise, clutter) gives no edges to vote.
        roi_b = blue[y0:y0 + self._roi_h, x0:x0 + self._roi_w]
        _, roi_b = cv2.threshold(roi_b, p.colour_threshold, 0, cv2.THRESH_TOZERO)
        found = cv2.HoughCircles(roi_b,
                                 cv2.HOUGH_GRADIENT, dp=1,
                                 minDist=max(2.0, 1.5 * p.min_radius),
                                 param1=80, param2=p.hough_accumulator,
                                 minRadius=int(round(_INNER * p.min_radius)),
                                 maxRadius=int(p.max_radius))
        circles, rejected = [], []
        if found is None:
            return circles, rejected
        thr = p.colour_threshold
        for u, v, r in found[0][:64]:
            u, v, r = float(u) + x0, float(v) + y0, float(r)
            # Candidates come sorted by votes; skip those on a circle already verified.
            if any((u - o[0]) ** 2 + (v - o[1]) ** 2 < (0.6 * o[2]) ** 2 for o in circles):
                continue
            # Cheap first test: the yellow disc must be near the candidate centre.
            iu, iv = int(u), int(v)
            if yellow[max(0, iv - 2):iv + 3, max(0, iu - 2):iu + 3].max(initial=0) <= thr:
                rejected.append((u, v, r, 'no yellow at the centre'))
                continue
            c = self._verify(blue, yellow, u, v, r)
            if isinstance(c, str):
                rejected.append((u, v, r, c))
                continue
            if any(math.hypot(c[0] - o[0], c[1] - o[1]) < 0.5 * min(c[2], o[2])
                   for o in circles):
                continue
            circles.append(c)
        return circles, rejected

    def _roi_maps(self, rgb: np.ndarray):
        """Colour maps filtered only around the coloured pixels (the landmark's region).

        Returns full-size blurred ``blue``, ``yellow`` (zero outside the region) and the region's
        top-left corner; sets ``self._roi_w``/``_roi_h``.  ``(None, None, (0, 0))`` when no pixel
        has the landmark's colours.
        """
        p = self.params
        blue0, yellow0 = colour_maps(rgb, 0.0)
        mask = cv2.compare(cv2.max(blue0, yellow0), p.colour_threshold, cv2.CMP_GT)
        x, y, w, h = cv2.boundingRect(mask)
        if w == 0 or h == 0:
            return None, None, (0, 0)
        pad = int(math.ceil(3 * p.blur_sigma)) + 4
        hh, ww = mask.shape
        x0, y0 = max(0, x - pad), max(0, y - pad)
        x1, y1 = min(ww, x + w + pad), min(hh, y + h + pad)
        blue = np.zeros_like(blue0)
        yellow = np.zeros_like(yellow0)
        if p.blur_sigma > 0:
            blue[y0:y1, x0:x1] = cv2.GaussianBlur(blue0[y0:y1, x0:x1], (0, 0), p.blur_sigma)
            yellow[y0:y1, x0:x1] = cv2.GaussianBlur(yellow0[y0:y1, x0:x1], (0, 0),
                                                    p.blur_sigma)
        else:
            blue[y0:y1, x0:x1] = blue0[y0:y1, x0:x1]
            yellow[y0:y1, x0:x1] = yellow0[y0:y1, x0:x1]
        self._roi_w, self._roi_h = x1 - x0, y1 - y0
        return blue, yellow, (x0, y0)

    def _assemble(self, circles: list, w: int, h: int) -> LandmarkObservation:
        """Four consistent circles -> identities (eq. 1); anything else -> not seen."""
        p = self.params
        n = len(circles)
        if any(c[0] - c[2] < p.border_margin or c[1] - c[2] < p.border_margin
               or c[0] + c[2] > w - 1 - p.border_margin or c[1] + c[2] > h - 1 - p.border_margin
               for c in circles):
            return LandmarkObservation(False, reason='circle cut by the image border',
                                       n_circles=n)
        if n < 4:
            return LandmarkObservation(False, reason=f'only {n} circles', n_circles=n)
        if n > 8:
            return LandmarkObservation(False, reason=f'{n} circles (ambiguous)', n_circles=n)
        good = []
        for quad in combinations(circles, 4):
            ordered = self._consistent(np.array(quad))
            if ordered is not None:
                good.append(ordered)
        if len(good) != 1:
            why = 'inconsistent circles' if not good else 'several landmarks (ambiguous)'
            return LandmarkObservation(False, reason=why, n_circles=n)
        quad = good[0]
        centres = quad[:, :2].copy()
        return LandmarkObservation(True, identities_from_centres(centres, self.cx), centres,
                                   quad[:, 2].copy(), '', n)

    # -- helpers ---------------------------------------------------------------------------
    def _verify(self, blue, yellow, u, v, r):
        """Check one Hough candidate; return (u, v, r_outer) refined, or the reason (str)."""
        p = self.params
        h, w = blue.shape
        thr = p.colour_threshold
        refine = _refine_kernel if self.use_kernel else _refine_reference
        status, u, v, r, area_y = refine(blue, yellow, thr, u, v, r)
        if status != 0:
            return _REFINE_FAILURES[int(status)]
        if not p.min_radius <= r <= p.max_radius:
            return f'radius {r:.1f} px out of range'
        disc_area = math.pi * (_DISC * r) ** 2
        if area_y < p.min_disc_fraction * disc_area or area_y > 2.5 * disc_area + 4:
            return f'yellow area {area_y:.0f} px vs {disc_area:.0f} expected'
        if not self._sample(yellow, u, v, 0.0, w, h)[0] > thr:
            return 'centre not yellow'
        # Max over three radii per direction: under oblique views the ring is an ellipse.
        ring = np.maximum.reduce([self._sample(blue, u, v, f * r, w, h)
                                  for f in (_INNER, _RING_MID, 1.0)])
        if np.mean(ring > thr) < 0.75:
            return 'no blue ring'
        if r >= 8.0:   # the white gap between disc and ring, where it is resolved
            gap_b = float(np.mean(self._sample(blue, u, v, _GAP_MID * r, w, h)))
            gap_y = float(np.mean(self._sample(yellow, u, v, _GAP_MID * r, w, h)))
            centre_y = float(self._sample(yellow, u, v, 0.0, w, h)[0])
            if gap_b > 0.8 * float(np.mean(ring)) or gap_y > 0.8 * centre_y:
                return 'no white gap'
        return (u, v, r)

    @staticmethod
    def _sample(img, u, v, radius, w, h):
        """Nearest-pixel samples of ``img`` on a circle (16 points; one point if radius 0)."""
        if radius == 0:
            xs, ys = np.array([u]), np.array([v])
        else:
            xs, ys = u + radius * _COS, v + radius * _SIN
        xi = np.minimum(np.maximum(np.rint(xs).astype(np.intp), 0), w - 1)
        yi = np.minimum(np.maximum(np.rint(ys).astype(np.intp), 0), h - 1)
        return img[yi, xi]

    def _consistent(self, quad: np.ndarray):
        """Order 4 circles (u, v, r) as TL, TR, BL, BR if they form the landmark, else None."""
        p = self.params
        radii = quad[:, 2]
        if radii.max() > p.max_radius_ratio * radii.min():
            return None
        by_row = quad[np.argsort(quad[:, 1], kind='stable')]
        top = by_row[:2][np.argsort(by_row[:2, 0])]
        bottom = by_row[2:][np.argsort(by_row[2:, 0])]
        tl, tr, bl, br = top[0], top[1], bottom[0], bottom[1]
        e_top, e_bot = tr[:2] - tl[:2], br[:2] - bl[:2]
        e_left, e_right = bl[:2] - tl[:2], br[:2] - tr[:2]
        lengths = np.array([np.hypot(*e) for e in (e_top, e_bot, e_left, e_right)])
        if lengths.min() <= 0:
            return None
        lo, hi = p.edge_radius_ratio
        rel = lengths / radii.mean()
        if rel.min() < lo or rel.max() > hi:
            return None
        if (max(lengths[0], lengths[1]) > p.max_edge_ratio * min(lengths[0], lengths[1])
                or max(lengths[2], lengths[3]) > p.max_edge_ratio * min(lengths[2], lengths[3])):
            return None
        # Horizontal edges roughly horizontal, vertical edges roughly vertical (roll < ~27 deg).
        if (abs(e_top[1]) > 0.5 * abs(e_top[0]) or abs(e_bot[1]) > 0.5 * abs(e_bot[0])
                or abs(e_left[0]) > 0.5 * abs(e_left[1])
                or abs(e_right[0]) > 0.5 * abs(e_right[1])):
            return None
        return np.stack([tl, tr, bl, br])
