"""The Nav-HTM paper's eq. (13) encoder: the 1024-bit layout bit by bit, ROI depth, clipping,
decoding."""
import math

import numpy as np
import pytest

from htm_core.params import nav_htm_encoder_config
from nav_htm.encoding import CATEGORIES, NavEncoder, NavEncodingConfig, PAPER_LAYOUT
from sensorimotor_common.rgbd import (BearingParams, landmark_bearing, landmark_bearing_reference,
                                      roi_bounds, roi_min_depth, roi_min_depth_reference)

FAR = 3.0        # m, beyond the 0.40 m threshold


def dense(indices, width=1024):
    out = np.zeros(width, dtype=np.uint8)
    out[indices] = 1
    return out


def field_string(bits, lo, hi):
    return ''.join(str(b) for b in dense(bits)[lo:hi])


@pytest.fixture(scope='module')
def enc():
    """The paper-literal eq. (13) layout (no range field)."""
    return NavEncoder(PAPER_LAYOUT)


def test_paper_layout_is_the_htm_core_nav_htm_encoder(enc):
    assert enc.encoder_config() == nav_htm_encoder_config()
    assert enc.width == 1024
    assert enc.config.offsets == {'category': 0, 'depth': 16, 'tran': 24, 'rot': 280,
                                  'reserved': 536}


def test_category_field_is_three_bits_shifted_by_the_category_number(enc):
    assert CATEGORIES == ('background', 'open_door', 'closed_door', 'chair', 'cabinet')
    for k, label in enumerate(CATEGORIES):
        bits = enc.encode(k, FAR, 0.0, 0.0)
        expected = '0' * k + '111' + '0' * (13 - k)
        assert field_string(bits, 0, 16) == expected
        assert np.array_equal(bits, enc.encode(label, FAR, 0.0, 0.0))
    # the paper's examples: "0111000..." is category 1 (open door), "00111..." category 2
    assert field_string(enc.encode('open_door', FAR, 0, 0), 0, 16).startswith('0111000')
    assert field_string(enc.encode('closed_door', FAR, 0, 0), 0, 16).startswith('00111000')


def test_whole_layout_bit_by_bit(enc):
    bits = enc.encode('chair', 0.30, 0.20, math.radians(-20.0))
    d = dense(bits)
    assert bits.dtype == np.int32 and np.all(np.diff(bits) > 0)
    assert bits.size == 3 + 1 + 21 + 21
    # category 3: bits 3, 4, 5
    assert np.flatnonzero(d[0:16]).tolist() == [3, 4, 5]
    # depth: only the least significant bit of the 8-bit field, absolute bit 23
    assert np.flatnonzero(d[16:24]).tolist() == [7]
    assert d[23] == 1
    # speeds: one run of 21 contiguous bits in each 256-bit field
    for lo in (24, 280):
        run = np.flatnonzero(d[lo:lo + 256])
        assert run.size == 21 and run[-1] - run[0] == 20
    # +20 cm/s: bucket round((20 + 50) / (100 / 235)) = 165 -> bits 24+165 .. 24+185
    assert np.flatnonzero(d[24:280])[0] == 165
    # -20 deg/s: bucket round(30 / (100 / 235)) = 70.5 -> 71 (rounding half up)
    assert np.flatnonzero(d[280:536])[0] == 71
    # reserved bits stay zero
    assert not d[536:].any()


def test_20_cm_per_s_and_20_deg_per_s_give_the_same_run(enc):
    bits = enc.encode(0, FAR, 0.20, math.radians(20.0))
    d = dense(bits)
    assert np.array_equal(d[24:280], d[280:536])
    assert d[24:280].sum() == 21


def test_speed_fields_are_ordered_and_distinct(enc):
    firsts = []
    for v in (-0.5, -0.2, -0.1, 0.0, 0.1, 0.2, 0.5):
        firsts.append(int(np.flatnonzero(dense(enc.encode(0, FAR, v, 0.0))[24:280])[0]))
    assert firsts == sorted(firsts) and len(set(firsts)) == len(firsts)
    assert firsts[0] == 0 and firsts[-1] == 256 - 21
    assert firsts[3] == 118                    # 0: bucket floor(50 * 2.35 + 0.5)


def test_depth_bit_threshold_40_cm(enc):
    for dmin, near in ((0.10, True), (0.399, True), (0.40, False), (0.41, False), (5.0, False),
                       (math.inf, False)):
        r = enc.encode_detailed(0, dmin, 0.0, 0.0)
        assert r.near is near
        assert bool(dense(r.indices)[23]) is near
        assert not dense(r.indices)[16:23].any()
        assert not r.depth_missing


def test_depth_bit_from_an_image_uses_only_the_central_roi(enc):
    img = np.full((120, 160), 2.0, dtype=np.float32)
    img[0:54, :] = 0.1                 # near, but above the ROI
    img[:, 0:72] = 0.1                 # near, left of the ROI
    img[66:, :] = 0.1                  # below
    img[:, 88:] = 0.1                  # right
    assert not enc.encode_detailed(0, img, 0, 0).near
    img[65, 87] = 0.35                 # one ROI corner pixel near
    r = enc.encode_detailed(0, img, 0, 0)
    assert r.near and r.min_depth == pytest.approx(0.35)
    img[65, 87] = 2.0
    img[54, 72] = 0.39                 # the other corner
    assert enc.encode_detailed(0, img, 0, 0).near


def test_roi_scaling_160x120_and_640x480():
    assert roi_bounds(640, 480) == (288, 352, 216, 264)          # 64 x 48 around the centre
    assert roi_bounds(160, 120) == (72, 88, 54, 66)              # 16 x 12
    assert roi_bounds(320, 240) == (144, 176, 108, 132)          # 32 x 24
    for w, h in ((640, 480), (160, 120)):
        x0, x1, y0, y1 = roi_bounds(w, h)
        img = np.full((h, w), 1.0, dtype=np.float32)
        img[y0:y1, x0:x1] = 0.3
        ring = np.ones((h, w), dtype=bool)
        ring[y0:y1, x0:x1] = False
        assert roi_min_depth(img) == pytest.approx(0.3)
        img[y0:y1, x0:x1] = 1.0
        img[ring] = 0.1                                          # everything outside near
        assert roi_min_depth(img) == pytest.approx(1.0)


def test_nan_pixels_are_ignored_and_an_all_nan_roi_is_flagged(enc):
    img = np.full((120, 160), np.nan, dtype=np.float32)
    img[60, 80] = 0.3
    assert roi_min_depth(img) == pytest.approx(0.3)
    assert enc.encode_detailed(0, img, 0, 0).near
    img[60, 80] = np.nan
    img[0, 0] = 0.1                                              # outside the ROI
    r = enc.encode_detailed(0, img, 0, 0)
    assert r.depth_missing and not r.near and math.isnan(r.min_depth)
    assert not dense(r.indices)[16:24].any()
    r = enc.encode_detailed(0, float('nan'), 0, 0)
    assert r.depth_missing and not r.near


def test_uint16_millimetre_depth_with_zero_as_no_reading():
    img = np.full((120, 160), 2000, dtype=np.uint16)
    img[60, 80] = 0                                              # no reading: ignored
    img[61, 80] = 350
    assert roi_min_depth(img) == pytest.approx(0.35)
    img[54:66, 72:88] = 0
    assert math.isnan(roi_min_depth(img))


def test_out_of_range_speeds_are_clipped_and_flagged(enc):
    r = enc.encode_detailed(0, FAR, 0.7, math.radians(-110.0))
    assert r.v_clipped and r.w_clipped
    top = enc.encode(0, FAR, 0.5, math.radians(-50.0))
    assert np.array_equal(r.indices, top)
    r = enc.encode_detailed(0, FAR, 0.5, math.radians(50.0))
    assert not r.v_clipped and not r.w_clipped
    r = enc.encode_detailed(0, FAR, -0.5000001, 0.0)
    assert r.v_clipped and not r.w_clipped


def test_decode_motion_round_trip_within_one_bucket(enc):
    dv, dw = enc.speed_resolution
    assert dv == pytest.approx(1.0 / 235.0) and dw == pytest.approx(math.radians(100 / 235))
    rng = np.random.default_rng(7)
    for v, w in zip(rng.uniform(-0.5, 0.5, 200), rng.uniform(-0.87, 0.87, 200)):
        m = enc.decode_motion(enc.encode(2, FAR, v, w))
        assert abs(m.v - v) <= 0.5 * dv + 1e-12
        assert abs(m.w - w) <= 0.5 * dw + 1e-12
        assert m.v_match == 1.0 and m.w_match == 1.0
    # the demonstrator's command set decodes to the nearest bucket centre
    m = enc.decode_motion(enc.encode(0, FAR, 0.2, math.radians(20.0)))
    assert m.v == pytest.approx(0.2, abs=dv) and math.degrees(m.w) == pytest.approx(20, abs=0.5)
    # a clipped speed decodes to the range end
    m = enc.decode_motion(enc.encode(0, FAR, 2.0, -2.0))
    assert m.v == pytest.approx(0.5) and m.w == pytest.approx(-math.radians(50.0))


def test_decode_motion_of_a_partial_or_dense_or_empty_prediction(enc):
    bits = enc.encode(0, FAR, 0.1, math.radians(-10.0))
    keep = bits[bits >= 24][::2]                     # half of the motion bits, no category
    m = enc.decode_motion(keep)
    assert m.v == pytest.approx(0.1, abs=enc.speed_resolution[0])
    assert math.degrees(m.w) == pytest.approx(-10.0, abs=0.5)
    assert 0.4 < m.v_match < 0.6
    assert enc.decode_motion(dense(bits)) == enc.decode_motion(bits)
    assert enc.decode_motion(dense(bits).astype(bool)) == enc.decode_motion(bits)
    m = enc.decode_motion(bits[bits < 24])
    assert math.isnan(m.v) and math.isnan(m.w) and m.v_match == 0.0
    assert enc.decode_category(bits) == 0 and not enc.decode_near(bits)
    assert enc.decode_category(enc.encode('cabinet', 0.2, 0, 0)) == 4
    assert enc.decode_near(enc.encode('cabinet', 0.2, 0, 0))


def test_decode_motion_of_scores_over_the_input_bits(enc):
    bits = enc.encode(0, FAR, -0.15, math.radians(30.0))
    scores = dense(bits).astype(np.float64)
    assert enc.decode_motion(scores) == enc.decode_motion(bits)      # 0/1 floats = bits
    rng = np.random.default_rng(11)
    noisy = scores * rng.uniform(0.5, 1.0, 1024) + rng.uniform(0.0, 0.3, 1024)
    m = enc.decode_motion(noisy)
    ref = enc.decode_motion(bits)
    dv, dw = enc.speed_resolution
    assert abs(m.v - ref.v) <= 2 * dv and abs(m.w - ref.w) <= 2 * dw
    assert 0.3 < m.v_match < 1.0
    assert math.isnan(enc.decode_motion(np.zeros(1024)).v)
    with pytest.raises(ValueError, match='non-negative'):
        enc.decode_motion(-noisy)


def test_bad_input_raises_clear_errors(enc):
    with pytest.raises(ValueError, match='unknown category'):
        enc.encode('sofa', FAR, 0, 0)
    with pytest.raises(ValueError, match='out of range'):
        enc.encode(5, FAR, 0, 0)
    with pytest.raises(ValueError, match='finite'):
        enc.encode(0, FAR, float('nan'), 0)
    with pytest.raises(ValueError, match='finite'):
        enc.encode(0, FAR, 0, float('inf'))
    with pytest.raises(ValueError, match='2-D'):
        enc.encode(0, np.zeros((4, 4, 3), np.float32), 0, 0)
    with pytest.raises(ValueError, match='dtype'):
        roi_min_depth(np.zeros((120, 160), np.int8))
    with pytest.raises(ValueError, match='out of range'):
        enc.decode_motion([1024])


def test_all_sizes_are_parameters():
    cfg = NavEncodingConfig(category_bits=10, depth_bits=4, depth_bit=0, speed_bits=64,
                            speed_active=7, speed_range=(-20.0, 20.0), total_bits=200,
                            depth_threshold=1.0, roi_size=(10, 10), roi_reference=(100, 100),
                            range_bits=0, category_echo_active=0, near_echo_active=0,
                            bearing_active=0)
    enc = NavEncoder(cfg)
    assert cfg.offsets == {'category': 0, 'depth': 10, 'tran': 14, 'rot': 78, 'reserved': 142}
    d = dense(enc.encode(1, 0.5, 0.2, 0.0), 200)
    assert np.flatnonzero(d[:10]).tolist() == [1, 2, 3]
    assert np.flatnonzero(d[10:14]).tolist() == [0]
    assert d[14:78].sum() == 7 and d[78:142].sum() == 7 and not d[142:].any()
    assert np.flatnonzero(d[14:78])[-1] == 63                    # 20 cm/s is the top
    assert roi_bounds(50, 50, cfg.roi_size, cfg.roi_reference) == (22, 27, 22, 27)
    with pytest.raises(ValueError, match='total_bits'):
        NavEncodingConfig(total_bits=500)
    with pytest.raises(ValueError, match='category bits'):
        NavEncodingConfig(category_bits=6)
    with pytest.raises(ValueError, match='odd'):
        NavEncodingConfig(speed_active=20)


WIDE_RANGE = {'range_bits': 256, 'bearing_active': 0}     # the layout before the bearing


def test_range_field_of_256_bits_fills_reserved_bits_536_to_791():
    enc = NavEncoder(NavEncodingConfig(category_echo_active=0, near_echo_active=0, **WIDE_RANGE))
    paper = NavEncoder(PAPER_LAYOUT)
    assert enc.width == 1024
    assert enc.config.offsets == {'category': 0, 'depth': 16, 'tran': 24, 'rot': 280,
                                  'range': 536, 'reserved': 792}
    first = {}
    for d in (0.1, 0.2, 0.3, 0.35, 0.4, 0.6, 1.0, 2.0, 4.0, 9.0, math.inf, math.nan):
        bits = enc.encode('chair', d, 0.2, 0.1)
        ref = paper.encode('chair', d, 0.2, 0.1)
        assert bits.size == ref.size + 21
        assert np.array_equal(bits[bits < 536], ref)           # the eq. (13) fields unchanged
        run = bits[bits >= 536]
        assert run.size == 21 and np.all(np.diff(run) == 1) and run[-1] < 792
        first[d] = int(run[0])
    # clipped to [0.2, 4] m; a missing depth reads as far
    assert first[0.1] == first[0.2] == 536 and first[4.0] == first[9.0] == 792 - 21
    assert first[math.inf] == first[math.nan] == first[4.0]
    # nearer is lower; the log scale resolves 5 cm near the stop finer than 1 m far away
    order = [first[d] for d in (0.2, 0.3, 0.35, 0.4, 0.6, 1.0, 2.0, 4.0)]
    assert order == sorted(order) and len(set(order)) == len(order)
    assert first[0.35] - first[0.3] > (first[2.0] - first[1.0]) / 10
    lin = NavEncoder(NavEncodingConfig(range_log=False, category_echo_active=0,
                                       near_echo_active=0, **WIDE_RANGE))
    step = lin.multi.field('range').resolution                 # cm per bucket
    assert lin.encode(0, 1.0, 0, 0)[-21] - lin.encode(0, 0.5, 0, 0)[-21] == \
        pytest.approx(50.0 / step, abs=1)
    # the motion decoding ignores the range field
    md = enc.decode_motion(enc.encode(0, 0.3, 0.2, math.radians(-20)))
    assert md.v == pytest.approx(0.2, abs=0.005) and math.degrees(md.w) == \
        pytest.approx(-20, abs=0.5)
    with pytest.raises(ValueError, match='range_active'):
        NavEncodingConfig(range_active=20)
    with pytest.raises(ValueError, match='range_limits'):
        NavEncodingConfig(range_limits=(0.0, 4.0))


def test_echo_fields_bit_by_bit():
    """Category echo 792-896 (21 bits per category, blocks apart), near echo 897-938 (far:
    the first 21, near: the next 21), reserved zeros 939-1023; the other fields as without."""
    enc = NavEncoder(NavEncodingConfig(**WIDE_RANGE))
    no_echo = NavEncoder(NavEncodingConfig(category_echo_active=0, near_echo_active=0,
                                           **WIDE_RANGE))
    assert enc.config.offsets == {'category': 0, 'depth': 16, 'tran': 24, 'rot': 280,
                                  'range': 536, 'category_echo': 792, 'near_echo': 897,
                                  'reserved': 939}
    assert enc.config.fields_width == 939
    for k, label in enumerate(CATEGORIES):
        for d, near in ((2.0, False), (0.35, True), (math.nan, False)):
            d_bits = dense(enc.encode(label, d, 0.1, -0.2), 1024)
            ref = dense(no_echo.encode(label, d, 0.1, -0.2), 1024)
            assert np.array_equal(d_bits[:792], ref[:792])
            assert np.flatnonzero(d_bits[792:897]).tolist() == list(range(21 * k, 21 * k + 21))
            first = 21 if near else 0
            assert np.flatnonzero(d_bits[897:939]).tolist() == list(range(first, first + 21))
            assert not d_bits[939:].any()
            assert d_bits[23] == near                           # the paper's depth bit agrees
    # the motion decoding ignores the echoes; each echo can be switched off on its own
    md = enc.decode_motion(enc.encode('closed_door', 0.3, 0.2, math.radians(10)))
    assert md.v == pytest.approx(0.2, abs=0.005)
    only_cat = NavEncodingConfig(near_echo_active=0, **WIDE_RANGE)
    assert only_cat.offsets['reserved'] == 897 and 'near_echo' not in only_cat.offsets
    assert NavEncodingConfig(category_echo_active=0, **WIDE_RANGE).offsets['near_echo'] == 792
    with pytest.raises(ValueError, match='near_echo_active'):
        NavEncodingConfig(near_echo_active=-1)


def test_near_echo_has_its_own_threshold_beyond_the_depth_bit():
    """The echo reads near below 0.45 m, the paper's depth bit below 0.40 m: a stop at
    0.39-0.41 m reads near in the echo either way."""
    enc = NavEncoder(NavEncodingConfig(**WIDE_RANGE))
    assert enc.config.near_echo_threshold == 0.45 and enc.config.depth_threshold == 0.40
    for d, bit, echo in ((0.39, True, True), (0.401, False, True), (0.449, False, True),
                         (0.451, False, False), (math.nan, False, False)):
        bits = dense(enc.encode('closed_door', d, 0.0, 0.0), 1024)
        assert bits[23] == bit, d
        first = 21 if echo else 0
        assert np.flatnonzero(bits[897:939]).tolist() == list(range(first, first + 21)), d
    same = NavEncoder(NavEncodingConfig(near_echo_threshold=0.40, **WIDE_RANGE))
    assert dense(same.encode('chair', 0.401, 0.0, 0.0), 1024)[897:918].all()    # far block
    for bad in (0.0, -0.1, math.nan, True):
        with pytest.raises(ValueError, match='near_echo_threshold'):
            NavEncodingConfig(near_echo_threshold=bad)


@pytest.mark.parametrize('config', [NavEncodingConfig(), PAPER_LAYOUT],
                         ids=['default', 'paper'])
def test_cached_bucket_bits_equal_the_multi_encoder(config, monkeypatch):
    """encode_detailed concatenates cached per-bucket (and per-value) bits: the same as
    MultiEncoder.encode, on fresh and on repeated buckets and values, also after the value
    cache was cleared, and a cached array cannot be changed by a caller."""
    import nav_htm.encoding as encoding
    monkeypatch.setattr(encoding, '_VALUE_CACHE', 64)     # cleared several times below
    enc = NavEncoder(config)
    rng = np.random.default_rng(3)
    depths = [math.nan, 0.05, 0.39, 0.41, 2.0, 3.9, 9.0]
    speeds = [-0.0, 0.0, 0.1, -0.25, 0.5, 0.9, -0.9]      # repeated values
    for i in range(600):
        v = float(rng.uniform(-0.7, 0.7)) if i % 2 else speeds[rng.integers(7)]
        w = float(rng.uniform(-1.2, 1.2)) if i % 3 else speeds[rng.integers(7)]
        args = (int(rng.integers(0, len(config.categories))), depths[rng.integers(7)], v, w)
        got = enc.encode_detailed(*args)
        want = enc.multi.encode(got.record)
        assert got.indices.dtype == want.dtype == np.int32
        assert got.indices.tolist() == want.tolist()
        assert NavEncoder(config).encode(*args).tolist() == want.tolist()   # cold cache
    bits = enc.encode(1, 2.0, 0.2, 0.0)
    bits[:] = 0                                          # the caller's copy only
    assert enc.encode(1, 2.0, 0.2, 0.0).tolist() == NavEncoder(config).encode(
        1, 2.0, 0.2, 0.0).tolist()
    with pytest.raises(ValueError, match="field 'category'"):
        enc.encode_record(dict(got.record, category=99))


def test_roi_min_depth_kernel_matches_the_reference():
    rng = np.random.default_rng(3)
    for trial in range(200):
        h, w = ((120, 160), (480, 640), (7, 9), (1, 1))[trial % 4]
        if trial % 2:
            img = rng.integers(0, 3000, (h, w)).astype(np.uint16)
            img[rng.random((h, w)) < 0.3] = 0
        else:
            img = rng.uniform(-0.5, 8.0, (h, w)).astype(np.float32 if trial % 4 else np.float64)
            img[rng.random((h, w)) < 0.3] = np.nan
            img[rng.random((h, w)) < 0.05] = np.inf
        if trial % 10 == 0:
            img[:] = 0                     # no valid pixel: NaN
        views = (img, np.asfortranarray(img), img[::-1, ::-1],
                 img.astype(img.dtype.newbyteorder('>')))
        for v in views:
            got, want = roi_min_depth(v), roi_min_depth_reference(v)
            assert (math.isnan(got) and math.isnan(want)) or got == want


def test_default_layout_with_the_landmark_bearing_bit_by_bit():
    """Default: range 536-685 (150 bits), category echo 686-790, near echo 791-832, bearing
    833-1018 (31 bits per bearing state, blocks apart; none in view the last block), reserved
    zeros 1019-1023; the fields before the bearing as without it."""
    enc = NavEncoder()
    no_bearing = NavEncoder(NavEncodingConfig(bearing_active=0))
    assert enc.config.offsets == {'category': 0, 'depth': 16, 'tran': 24, 'rot': 280,
                                  'range': 536, 'category_echo': 686, 'near_echo': 791,
                                  'bearing': 833, 'reserved': 1019}
    assert enc.config.bearing_states == 6 and enc.config.bearing_bits == 186
    for bearing, state in ((-19.0, 0), (-8.5, 0), (-5.0, 1), (-2.9, 2), (0.0, 2), (2.9, 2),
                           (3.0, 3), (7.9, 3), (8.0, 4), (20.0, 4), (20.5, 5), (-25.0, 5),
                           (math.nan, 5), (None, 5)):
        assert enc.config.bearing_state(bearing) == state, bearing
        bits = dense(enc.encode('chair', 2.0, 0.2, 0.0, bearing))
        ref = dense(no_bearing.encode('chair', 2.0, 0.2, 0.0))
        assert np.array_equal(bits[:833], ref[:833])
        assert np.flatnonzero(bits[833:1019]).tolist() == list(range(31 * state, 31 * state + 31))
        assert not bits[1019:].any()
        # the node reads the bearing back from the SDR: the same state
        back = enc.decode_bearing(np.flatnonzero(bits))
        assert enc.config.bearing_state(back) == state
        assert (state == 5) == math.isnan(back)
    # the motion decoding ignores the bearing; the paper's layout has no bearing field
    md = enc.decode_motion(enc.encode('chair', 2.0, 0.2, math.radians(-5), 4.0))
    assert md.v == pytest.approx(0.2, abs=0.005)
    assert math.degrees(md.w) == pytest.approx(-5, abs=0.5)
    assert 'bearing' not in PAPER_LAYOUT.offsets and math.isnan(
        NavEncoder(PAPER_LAYOUT).decode_bearing(np.arange(3)))
    assert np.array_equal(NavEncoder(PAPER_LAYOUT).encode(1, 2.0, 0.2, 0.0, 5.0),
                          NavEncoder(PAPER_LAYOUT).encode(1, 2.0, 0.2, 0.0))
    with pytest.raises(ValueError, match='bearing_thresholds'):
        NavEncodingConfig(bearing_thresholds=(8.0, 3.0))
    with pytest.raises(ValueError, match='bearing limit'):
        NavEncodingConfig(bearing=BearingParams(limit=5.0))
    with pytest.raises(ValueError, match='bearing band'):
        BearingParams(band=0.7)
    # a saved config's JSON form round-trips, the bearing parameters nested
    cfg = NavEncodingConfig(bearing=BearingParams(band=0.1))
    assert NavEncodingConfig(**cfg.to_dict()) == cfg
    # a model saved with flat bearing_* fields loads with the same parameters
    from nav_htm.model import NavHTMConfig
    saved = NavHTMConfig(encoding=cfg).to_json()
    flat = dict(saved['encoding'])
    flat.update({f'bearing_{k}': v for k, v in flat.pop('bearing').items()})
    assert NavHTMConfig.from_json({**saved, 'encoding': flat}).encoding == cfg
    with pytest.raises(ValueError, match='bearing must be'):
        enc.encode('chair', 2.0, 0.2, 0.0, 'left')


def _scene(width=160, height=120, wall=(219, 209, 184)):
    rgb = np.empty((height, width, 3), dtype=np.uint8)
    rgb[:] = wall
    depth = np.full((height, width), 3.0, dtype=np.float32)
    return rgb, depth


def test_landmark_bearing_of_coloured_and_cool_grey_landmarks():
    """A red patch right of the centre reads a negative bearing (left positive), the same
    patch nearer than 1 m none; a bluish-grey cabinet counts, beige walls and the dim far
    corridor do not; a landmark beyond the limit is none in view."""
    rgb, depth = _scene()
    assert math.isnan(landmark_bearing(rgb, depth))                  # walls only
    f = 80.0 / math.tan(math.radians(28.5))
    cols = slice(100, 110)                                           # mean column 104.5
    want = -math.degrees(math.atan((104.5 - 79.5) / f))
    red = rgb.copy()
    red[:, cols] = (217, 26, 26)
    assert landmark_bearing(red, depth) == pytest.approx(want, abs=1e-9)
    near = depth.copy()
    near[:, cols] = 0.8
    assert math.isnan(landmark_bearing(red, near))                  # just passed / reached
    cabinet = rgb.copy()
    cabinet[:, 40:50] = (102, 107, 117)
    assert landmark_bearing(cabinet, depth) == pytest.approx(
        -math.degrees(math.atan((44.5 - 79.5) / f)), abs=1e-9)
    dim = rgb.copy()
    dim[:, 40:50] = (77, 79, 92)
    assert math.isnan(landmark_bearing(dim, depth))
    far_off = rgb.copy()
    far_off[:, 150:158] = (217, 26, 26)                              # about 25 deg right
    assert math.isnan(landmark_bearing(far_off, depth))
    mm = (depth * 1000).astype(np.uint16)
    assert landmark_bearing(red, mm) == pytest.approx(want, abs=1e-9)
    with pytest.raises(ValueError, match='same size'):
        landmark_bearing(red, depth[:, :80])
    with pytest.raises(ValueError, match='uint8'):
        landmark_bearing(red.astype(np.float32), depth)


def test_landmark_bearing_kernel_matches_the_reference():
    rng = np.random.default_rng(5)
    for _ in range(20):
        rgb = rng.integers(0, 256, size=(48, 64, 3), dtype=np.uint8)
        depth = rng.uniform(0.2, 5.0, size=(48, 64)).astype(np.float32)
        depth[rng.random((48, 64)) < 0.1] = np.nan
        params = BearingParams(band=0.2, limit=40.0)
        a, b = (landmark_bearing(rgb, depth, params),
                landmark_bearing_reference(rgb, depth, params))
        assert (math.isnan(a) and math.isnan(b)) or a == pytest.approx(b, abs=1e-9)
