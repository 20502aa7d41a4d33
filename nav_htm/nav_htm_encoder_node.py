"""nav_htm_encoder: RGB-D image and motion -> the eq. (13) SDR of Zhang et al. 2018, once per
sample.

Subscribes the colour image, the depth image and ``/cmd_vel`` or ``/odom``.  The motion fields
take the command in force at the sample (the last ``/cmd_vel``, as the model is trained), or
with ``motion_source:=odom`` the measured twist of the sample's odometry (the paper's "motion
data from the motion sensors"; in lockstep /cmd_vel and the next observation come from two
publishers, so ``odom`` is the race-free choice there).  A sample is the colour frame, the
depth frame and (with ``odom``) the odometry of one stamp (exact stamps in lockstep;
within ``sync_tolerance`` otherwise), taken at most once per ``sample_period`` of sim time (the
paper samples at 1 Hz; in lockstep every observation whose stamp is a sample period after the
last one).  The image category comes from the
:class:`~nav_htm.image_category.ImageCategoryClassifier` in ``model_dir``; the SDR from
:class:`~nav_htm.encoding.NavEncoder`.

Each sample is published twice: the SDR on ``/nav_htm/sdr`` (sensorimotor_interfaces/Sdr,
stamped with the observation: :func:`sensorimotor_common.conversions.sdr_to_msg`) and its
decoded record on ``/nav_htm/record`` (sensorimotor_interfaces/NavRecord: the SDR, ``seq``,
``category``, ``label``, ``confidence``, ``min_depth`` m (NaN = missing), ``near``, ``linear``
m/s, ``angular`` rad/s and the flags ``depth_missing``, ``linear_clipped``,
``angular_clipped``), which the Nav-HTM node reads: it carries the exact ROI minimum and the
motion as fields.  :func:`record_message` and :func:`decode_record` convert between the message
and the record dict of :func:`sample_record`.

Bad input never stops the node (throttled warnings,
:mod:`sensorimotor_common.inputs`): an image of the wrong size or encoding is dropped; a
depth frame that has not arrived ``depth_wait`` wall seconds after its colour frame and
odometry makes a sample with the depth missing (near bit off, flagged); a duplicate or
out-of-order stamp is dropped, and so is one more than ``stamp_tolerance`` from the node's
clock (never adopted, so one bad stamp cannot stall the stream); speeds outside [-50, 50]
cm/s or deg/s are clipped and flagged.  ``~/reset`` (std_srvs/Trigger) drops every buffered
frame and forgets the streams' last stamps.  The per-sample stage times keep the last
:data:`STAGE_LOG_ROWS` samples.
"""
from __future__ import annotations

from collections import deque
from dataclasses import replace
import json
import math
from pathlib import Path
import sys
import time

import numpy as np
from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from nav_htm.encoding import NavEncoder, NavEncodingConfig
from sensorimotor_common.rgbd import landmark_bearing
from nav_htm.image_category import ImageCategoryClassifier
from sensorimotor_common import topics
from sensorimotor_common.cli import entry_point
from sensorimotor_common.conversions import (finite_twist, image_to_array, ns_to_stamp,
                                             sdr_to_msg, stamp_to_ns)
from sensorimotor_common.inputs import check_record, Field, guarded, StampGuard, Warnings
from sensorimotor_common.model_services import succeeded
from sensorimotor_common.node_runner import events_executor, run_node
from sensorimotor_common.parameters import declare, ParamSpec, register

NODE_NAME = 'nav_htm_encoder'
WARN_PERIOD = 5.0
CLASSIFIER_FILE = 'image_category.npz'
_BUFFER = 8  # stamps kept per stream while waiting for the other streams
STAGE_LOG_ROWS = 100_000   # stage-time rows kept (the last ones): bounded memory for any run

PARAMETERS = register(NODE_NAME, (
    ParamSpec('model_dir', '', 'folder of the trained model (holds the image category '
              'classifier); required'),
    ParamSpec('classifier_file', CLASSIFIER_FILE, 'file name of the classifier in model_dir'),
    ParamSpec('sample_period', 1.0, 'sim seconds between samples (Zhang et al. 2018: 1 Hz); in '
              'lockstep keep it <= the bridge control period', 0.001, 60.0),
    ParamSpec('motion_source', 'cmd_vel', 'motion input: cmd_vel (the last command, i.e. the '
              'command in force at the sample, what nav_htm_train learns from) or odom (the '
              'measured twist)', choices=('cmd_vel', 'odom')),
    ParamSpec('sync_tolerance', 0.0, 'largest stamp difference, s, between colour, depth and '
              'odometry of one sample; 0 = exact stamps (lockstep)', 0.0, 1.0),
    ParamSpec('depth_wait', 0.5, 'wall seconds to wait for the depth frame of a sample before '
              'encoding it with the depth missing', 0.0, 60.0),
    ParamSpec('stage_log', '', 'file the per-sample stage times are written to when the node '
              'stops (JSON lines, see STAGES; nav_htm_benchmark reads it); empty = none'),
), 'nav_htm_encoder.yaml')

STAGES = ('stamp_ns', 't_color', 't_complete', 't_classified', 't_encoded', 't_published')
"""Fields of a stage-time row: the sample's stamp, then ``time.perf_counter()`` (the system's
monotonic clock, comparable between processes) at the colour frame's callback, at the callback
that completed the sample (depth or odometry), after the classification, after eq. (13), and
after both messages were published."""


def sample_record(stamp_ns: int, seq: int, enc, label: str, confidence: float,
                  speed_range=(-50.0, 50.0), bits: bool = True) -> dict:
    """The record of one :class:`~nav_htm.encoding.NavEncoding` as the dict that
    :func:`record_message` puts in a NavRecord (speeds as encoded: clipped to ``speed_range``
    cm/s and deg/s, in m/s and rad/s; ``min_depth_m`` None when missing); ``bits=False`` leaves
    the active bits out (the in-process hand-off, which does not read them)."""
    lo, hi = speed_range
    tran = min(max(float(enc.record['tran']), lo), hi)
    rot = min(max(float(enc.record['rot']), lo), hi)
    return {
        'stamp_ns': int(stamp_ns), 'seq': int(seq), **({'bits': enc.indices.tolist()}
                                                       if bits else {}),
        'category': int(enc.record['category']), 'label': label,
        'confidence': float(confidence),
        'min_depth_m': None if enc.depth_missing else float(enc.min_depth),
        'near': bool(enc.near), 'depth_missing': bool(enc.depth_missing),
        'v_mps': tran / 100.0, 'w_radps': math.radians(rot),
        'v_clipped': bool(enc.v_clipped), 'w_clipped': bool(enc.w_clipped),
        'bearing_deg': float(enc.bearing_deg) if math.isfinite(enc.bearing_deg) else None}


def record_message(rec: dict, width: int, frame_id: str = ''):
    """A :func:`sample_record` dict -> sensorimotor_interfaces/NavRecord (no ``bits``: an
    empty SDR)."""
    from sensorimotor_interfaces.msg import NavRecord
    msg = NavRecord(seq=int(rec['seq']), category=int(rec['category']),
                    label=str(rec.get('label', '')), confidence=float(rec.get('confidence',
                                                                             math.nan)),
                    min_depth=math.nan if rec['min_depth_m'] is None else float(
                        rec['min_depth_m']),
                    near=bool(rec.get('near', False)),
                    depth_missing=bool(rec.get('depth_missing', False)),
                    linear=float(rec['v_mps']), angular=float(rec['w_radps']),
                    linear_clipped=bool(rec.get('v_clipped', False)),
                    angular_clipped=bool(rec.get('w_clipped', False)))
    msg.header.stamp = ns_to_stamp(int(rec['stamp_ns']))
    msg.header.frame_id = frame_id
    msg.sdr.header = msg.header
    msg.sdr.width = int(width)
    msg.sdr.active = [int(b) for b in rec.get('bits', ())]
    return msg


def load_classifier(model_dir: str, filename: str = CLASSIFIER_FILE) -> ImageCategoryClassifier:
    """The classifier of a model folder; ValueError naming the problem."""
    if not model_dir:
        raise ValueError('parameter model_dir is not set (the folder written by nav_htm_train)')
    path = Path(model_dir) / filename
    if not path.is_file():
        raise ValueError(f'no image category classifier at {path}')
    try:
        return ImageCategoryClassifier.load(path)
    except (ValueError, OSError, KeyError) as exc:
        raise ValueError(f'cannot load the image category classifier {path}: {exc}') from None


class NavEncoderNode(Node):
    """Colour + depth + odometry of one stamp in, SDR and record out."""

    def __init__(self, **kwargs):
        super().__init__(NODE_NAME, **kwargs)
        self.params = p = declare(self, PARAMETERS)
        self.classifier = load_classifier(p['model_dir'], p['classifier_file'])
        self.encoder = NavEncoder(encoding_of(p['model_dir']))
        h, w = self.classifier.image_shape
        self.image_size = (w, h)
        self.samples = 0
        self.stage_times = deque(maxlen=STAGE_LOG_ROWS)   # per sample: STAGES
        self.warnings = Warnings(self)    # warning kind -> count (tests, the final log line)
        self.stamps = StampGuard(self, self.warnings)
        # stamp ns -> ((H, W, 3) uint8 frame, its encoding, perf_counter at its callback)
        self._color = {}
        self._t_callback = 0.0        # perf_counter at the entry of the current callback
        self._depth = {}              # stamp ns -> (H, W) depth array
        self._odom = {}               # stamp ns -> (v, w)
        self._pending_since = {}      # colour stamp -> wall time it had colour and odometry
        self._last_sample_ns = None
        self._cmd = (0.0, 0.0)
        self._frame_id = ''           # frame of the colour images (stamped on the outputs)
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        # composed process: sink(record dict, perf_counter) gets every sample in-process
        # before the topics are published (see nav_htm.nav_htm_composed); None = topics only
        self.sink = None
        self._sdr_pub = self.create_publisher(topics.NAV_SDR.message_class(), topics.NAV_SDR.name,
                                              topics.NAV_SDR.qos_profile())
        self._rec_pub = self.create_publisher(topics.NAV_RECORD.message_class(),
                                              topics.NAV_RECORD.name,
                                              topics.NAV_RECORD.qos_profile())
        # only the motion source's topic: every subscription costs the executor a wake-up
        motion = ((topics.ODOM, self._on_odom) if p['motion_source'] == 'odom'
                  else (topics.CMD_VEL, self._on_cmd))
        self._image_subs = []
        for topic, cb in ((topics.COLOR_IMAGE, self._on_color),
                          (topics.DEPTH_IMAGE, self._on_depth), motion):
            sub = self.create_subscription(topic.message_class(), topic.name,
                                           guarded(self.warnings, topic.name, cb),
                                           topic.qos_profile(),
                                           qos_overriding_options=topic.qos_overriding())
            if topic is not motion[0]:
                self._image_subs.append(sub)
        self.sensors_matched = False
        self.create_timer(0.05, self._check_pending, clock=self._steady)
        from std_srvs.srv import Trigger
        self.create_service(Trigger, '~/reset', self._on_reset)
        # compile the feature kernel now, not on the first sample
        self.classifier.predict_index(np.zeros((h, w, 3), np.uint8))
        from sensorimotor_common.diagnostics import NodeDiagnostics
        self.diagnostics = NodeDiagnostics(self)
        self.diagnostics.set_model(classifier=str(Path(p['model_dir']) / p['classifier_file']),
                                   sdr_width=self.encoder.width)
        self.get_logger().info(
            f'nav_htm_encoder ready: classifier {len(self.classifier.categories)} categories at '
            f'{w}x{h}, SDR {self.encoder.width} bits, sample period {p["sample_period"]:g} s, '
            f'motion from {p["motion_source"]}')

    # --- helpers ------------------------------------------------------------------------------
    def _warn(self, key: str, text: str):
        self.warnings.warn(key, text, rejected=key)

    def _fresh(self, stream: str, ns: int) -> bool:
        """False (with a warning) for a stamp not newer than the last one of ``stream``, or
        far from the node's clock (:class:`~sensorimotor_common.inputs.StampGuard`)."""
        return self.stamps.check(stream, ns)

    def _on_reset(self, request, response):
        """~/reset: drop the buffered frames and forget the last stamps of every stream."""
        self._color.clear()
        self._depth.clear()
        self._odom.clear()
        self._pending_since.clear()
        self._last_sample_ns = None
        self.stamps.reset()
        return succeeded(self, response, 'encoder reset: buffers dropped, stamps forgotten')

    @staticmethod
    def _keep(buffer: dict, ns: int, value):
        buffer[ns] = value
        while len(buffer) > _BUFFER:
            del buffer[min(buffer)]

    def _match(self, buffer: dict, ns: int):
        """The stamp in ``buffer`` nearest ``ns`` within sync_tolerance, or None."""
        if ns in buffer:
            return ns
        tol = int(round(self.params['sync_tolerance'] * 1e9))
        if not buffer or tol == 0:
            return None
        best = min(buffer, key=lambda k: abs(k - ns))
        return best if abs(best - ns) <= tol else None

    # --- subscriptions ------------------------------------------------------------------------
    def _checked_frame(self, msg, stream: str, encodings: tuple, name: str):
        """The stamp and pixels of an image of ``stream`` ('color' or 'depth'), or None (a
        throttled warning) when its encoding is not one of ``encodings``, it is malformed,
        not of the classifier's size, or its stamp is not fresh."""
        self._t_callback = time.perf_counter()
        self.diagnostics.received(stream)
        ns = stamp_to_ns(msg.header.stamp)
        if msg.encoding not in encodings:
            self._warn('encoding', f'{name} image encoding {msg.encoding!r} is not '
                       f'{"/".join(encodings)}: dropped.')
            return None
        try:
            frame = image_to_array(msg)
        except ValueError as exc:
            self._warn('image', f'Malformed {name.lower()} image: {exc}; dropped.')
            return None
        if (frame.shape[1], frame.shape[0]) != self.image_size:
            self._warn('size', f'{name} image is {frame.shape[1]}x{frame.shape[0]}, the '
                       f'classifier needs {self.image_size[0]}x{self.image_size[1]}: dropped.')
            return None
        return (ns, frame) if self._fresh(stream, ns) else None

    def _on_color(self, msg):
        checked = self._checked_frame(msg, 'color', ('rgb8', 'bgr8'), 'Colour')
        if checked is None:
            return
        ns, frame = checked
        self._frame_id = msg.header.frame_id
        self._keep(self._color, ns, (frame, msg.encoding, self._t_callback))
        self._try_sample(ns)

    def _on_depth(self, msg):
        checked = self._checked_frame(msg, 'depth', ('32FC1', '16UC1'), 'Depth')
        if checked is None:
            return
        ns, depth = checked
        self._keep_and_sample(self._depth, ns, depth)

    def _on_odom(self, msg):
        self.diagnostics.received('odom')
        self._t_callback = time.perf_counter()
        ns = stamp_to_ns(msg.header.stamp)
        twist = finite_twist(msg.twist.twist)
        if twist is None:
            self._warn('motion', 'Non-finite odometry twist: dropped.')
            return
        if self._fresh('odom', ns):
            self._keep_and_sample(self._odom, ns, twist)

    def _keep_and_sample(self, buffer: dict, ns: int, value):
        """Keep a depth image or a twist of stamp ``ns``; try the sample of the colour frame
        it matches."""
        self._keep(buffer, ns, value)
        match = self._match(self._color, ns)
        if match is not None:
            self._try_sample(match)

    def _on_cmd(self, msg):
        self.diagnostics.received('cmd_vel')
        twist = finite_twist(msg)
        if twist is None:
            self._warn('motion', 'Non-finite /cmd_vel: ignored.')
            return
        self._cmd = twist

    # --- sampling -----------------------------------------------------------------------------
    def _due(self, ns: int) -> bool:
        period = int(round(self.params['sample_period'] * 1e9))
        return self._last_sample_ns is None or ns - self._last_sample_ns >= period - 1000

    def _try_sample(self, ns: int):
        """Encode the sample of colour stamp ``ns`` once its depth and odometry are in."""
        if ns not in self._color or not self._due(ns):
            return
        odom = self._match(self._odom, ns)
        if odom is None and self.params['motion_source'] == 'odom':
            return
        depth = self._match(self._depth, ns)
        if depth is None:
            self._pending_since.setdefault(ns, time.monotonic())
            return
        self._sample(ns, self._depth[depth], odom)

    def _check_pending(self):
        """Encode samples whose depth frame did not come within depth_wait (depth missing);
        say once when both image streams have a matched publisher (graphs wait for it)."""
        if not self.sensors_matched and all(sub.get_publisher_count() > 0
                                            for sub in self._image_subs):
            self.sensors_matched = True
            self.get_logger().info('Sensor streams matched (colour, depth).')
        now = time.monotonic()
        for ns, since in sorted(self._pending_since.items()):
            if ns not in self._color or not self._due(ns):
                del self._pending_since[ns]
            elif now - since >= self.params['depth_wait']:
                self._warn('depth', f'No depth frame for the sample at {ns * 1e-9:.3f} s: '
                           'encoded with the depth missing.')
                self._t_callback = time.perf_counter()
                self._sample(ns, float('nan'), self._match(self._odom, ns))

    def _sample(self, ns: int, depth, odom_ns):
        self._pending_since.pop(ns, None)
        frame, encoding, t_color = self._color.pop(ns)
        for old in [k for k in self._color if k < ns]:
            del self._color[old]
        v, w = self._odom[odom_ns] if self.params['motion_source'] == 'odom' else self._cmd
        k, confidence = self.classifier.predict_index(frame, encoding)
        t_classified = time.perf_counter()
        bearing = math.nan
        if isinstance(depth, np.ndarray):
            rgb = frame[..., ::-1] if encoding == 'bgr8' else frame
            try:
                bearing = landmark_bearing(rgb, depth, self.encoder.config.bearing)
            except ValueError as exc:       # e.g. colour and depth frames of other sizes
                self._warn('bearing', f'No landmark bearing at {ns * 1e-9:.3f} s: {exc}')
        enc = self.encoder.encode_detailed(k, depth, v, w, bearing)
        t_encoded = time.perf_counter()
        if enc.v_clipped or enc.w_clipped:
            self._warn('range', f'Speed ({v:.3f} m/s, {w:.3f} rad/s) is outside '
                       f'[-50, 50] cm/s or deg/s: clipped.')
        if enc.depth_missing and not isinstance(depth, float):
            self._warn('depth', f'No valid depth pixel in the ROI at {ns * 1e-9:.3f} s: depth '
                       'missing.')
        self._last_sample_ns = ns
        self.samples += 1
        label = self.classifier.categories[k]
        # a topic without a matched subscriber gets no message built (nothing would be sent)
        publish_record = self._rec_pub.get_subscription_count() > 0
        rec = sample_record(ns, self.samples, enc, label, confidence,
                            self.encoder.config.speed_range, bits=publish_record)
        if self.sink is not None:
            # composed (nav_htm_composed): the record goes to the Nav-HTM node in this
            # process first, as the dict decode_record would give (without the bits, which
            # it does not read; a copy, as checking normalizes in place); the topics follow
            self.sink(checked_record({k: v for k, v in rec.items() if k != 'bits'},
                                     self.encoder.width), time.perf_counter())
        if publish_record:
            self._rec_pub.publish(record_message(rec, self.encoder.width, self._frame_id))
        if self._sdr_pub.get_subscription_count():
            self._sdr_pub.publish(sdr_to_msg(enc.indices, self.encoder.width, ns_to_stamp(ns),
                                             self._frame_id))
        self.stage_times.append((ns, t_color, self._t_callback, t_classified, t_encoded,
                                 time.perf_counter()))
        self.diagnostics.add_step(t_encoded - self._t_callback)
        self.diagnostics.set_value('samples', self.samples)

    def summary(self) -> str:
        """Samples, warnings and stage times, as a log sentence."""
        text = f'{self.samples} samples, warnings {self.warnings}'
        if self.stage_times:
            cls = sorted(t[3] - t[2] for t in self.stage_times)
            enc = sorted(t[4] - t[3] for t in self.stage_times)
            text += (f', classification median {cls[len(cls) // 2] * 1e3:.2f} ms, eq. 13 '
                     f'encoding median {enc[len(enc) // 2] * 1e3:.2f} ms')
        return text

    def write_stage_log(self):
        """Write :attr:`stage_times` to the ``stage_log`` file, if set (atomically)."""
        write_stage_log(self.params['stage_log'], STAGES, self.stage_times)


def write_stage_log(path: str, fields, rows):
    """Rows of stage times as JSON lines (one object per row, keys ``fields``) to ``path``
    (temp file + rename); nothing when ``path`` is empty."""
    if not path:
        return
    from sensorimotor_common.atomic import atomic_open
    with atomic_open(Path(path), 'w') as f:
        for row in rows:
            f.write(json.dumps(dict(zip(fields, row))) + '\n')


def encoding_of(model_dir: str):
    """The encoding layout of the Nav-HTM model in ``model_dir`` (so the SDR published is the
    one the model sees), or the default layout when the folder holds no Nav-HTM model."""
    from nav_htm.model import MANIFEST, load_config
    if not model_dir or not (Path(model_dir) / MANIFEST).exists():
        return NavEncodingConfig()
    return load_config(model_dir).encoding


def record_fields(categories: int = 64, width: int = 1024) -> tuple:
    """The fields of a record dict (:func:`sample_record`, handed over in-process) the
    Nav-HTM node reads, with their limits (:class:`~sensorimotor_common.inputs.Field`):
    ``categories`` image categories of the model, an SDR ``width`` bits wide."""
    return (
        Field('stamp_ns', 'stamp'),
        Field('category', 'int', 0, max(0, int(categories) - 1)),
        Field('v_mps', 'float', -100.0, 100.0),
        Field('w_radps', 'float', -100.0, 100.0),
        Field('min_depth_m', 'float', 0.0, 1e3, required=False, nullable=True,
              default=float('nan')),
        Field('seq', 'int', 0, required=False),
        Field('bearing_deg', 'float', -180.0, 180.0, required=False, nullable=True,
              default=float('nan')),
        Field('bits', 'int_array', 0, int(width) - 1, required=False, max_length=int(width)),
    )


RECORD_FIELDS = record_fields()
# sensorimotor_interfaces/NavRecord field -> the record dict key it gives
MESSAGE_KEYS = (('header.stamp', 'stamp_ns'), ('seq', 'seq'), ('category', 'category'),
                ('linear', 'v_mps'), ('angular', 'w_radps'), ('min_depth', 'min_depth_m'),
                ('sdr.active', 'bits'))


def message_fields(categories: int = 64, width: int = 1024) -> tuple:
    """The fields of a NavRecord message the Nav-HTM node reads: the limits of
    :func:`record_fields` under the message's names (``min_depth`` NaN: no depth frame),
    and ``sdr.width`` 0 (no SDR) or ``width``."""
    by_key = {f.name: f for f in record_fields(categories, width)}
    return tuple(replace(by_key[key], name=name, required=True) for name, key in MESSAGE_KEYS) \
        + (Field('sdr.width', 'int', choices=(0, int(width))),)


def decode_record(msg, width: int = 1024, fields=None) -> dict:
    """A sensorimotor_interfaces/NavRecord, every field the node reads checked against
    ``fields`` (default :func:`message_fields` for ``width`` bits), as the record dict of
    :func:`sample_record` (``min_depth_m`` NaN when missing; ``bits`` only when the SDR is
    not empty); :class:`~sensorimotor_common.inputs.BadField` (a ValueError) naming the
    first bad field."""
    checked = check_record(msg, fields if fields is not None else message_fields(width=width))
    rec = {key: checked[name] for name, key in MESSAGE_KEYS}
    if len(rec['bits']):
        rec['bits'] = rec['bits'].tolist()
    else:
        del rec['bits']
    rec.update(label=msg.label, confidence=msg.confidence, near=bool(msg.near),
               depth_missing=bool(msg.depth_missing), v_clipped=bool(msg.linear_clipped),
               w_clipped=bool(msg.angular_clipped))
    return rec


def checked_record(rec, width: int = 1024, fields=None) -> dict:
    """The checked fields of a record (:func:`sample_record` handed over in-process, or
    anything with these fields): a new dict of
    :func:`record_fields` (``fields``, default for ``width`` bits) with ``min_depth_m``
    None -> NaN; :class:`~sensorimotor_common.inputs.BadField` (a ValueError) naming the
    first bad field."""
    return check_record(rec, fields if fields is not None else record_fields(width=width))


__all__ = ['NavEncoderNode', 'PARAMETERS', 'RECORD_FIELDS', 'checked_record', 'decode_record',
           'load_classifier', 'message_fields', 'record_fields', 'record_message',
           'sample_record']


@entry_point(NODE_NAME, ros=True)
def main(args=None):
    """Entry point: ``nav_htm_encoder --ros-args -p model_dir:=MODEL -p use_sim_time:=true``."""
    def on_exit(node):
        print(f'nav_htm_encoder stopped: {node.summary()}.', file=sys.stderr, flush=True)
        node.write_stage_log()

    return run_node(NavEncoderNode, NODE_NAME, args=args, on_exit=on_exit,
                    executor=events_executor)


if __name__ == '__main__':
    sys.exit(main())
