"""nav_htm_encoder and nav_htm in-process with rclpy (one Context per test).

The encoder gets a real (small) image category classifier trained here on plain-colour frames;
the Nav-HTM node a real small NavHTM trained here on a short synthetic route.
"""
import math
import os
from pathlib import Path
import subprocess
import sys

import numpy as np
import pytest

rclpy = pytest.importorskip('rclpy')

from nav_msgs.msg import Odometry  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402

from nav_htm.nav_htm_encoder_node import NavEncoderNode  # noqa: E402
from nav_htm.encoding import NavEncoder  # noqa: E402
from nav_htm.image_category import ImageCategoryClassifier, ImageCategoryConfig  # noqa: E402
from spinning import publisher, recorded, Spinning  # noqa: E402  (test/node helper)
from sensorimotor_common import topics  # noqa: E402
from sensorimotor_common.rgbd import landmark_bearing  # noqa: E402
from sensorimotor_common.conversions import (array_to_image, msg_to_sdr,  # noqa: E402
                                             ns_to_stamp)

W, H = 32, 24
# plain colours the classifier learns: background grey, open door green, closed door brown
COLOURS = {'background': (128, 128, 128), 'open_door': (30, 200, 30),
           'closed_door': (140, 70, 20)}


def _frame(label, rng=None):
    frame = np.empty((H, W, 3), np.uint8)
    frame[:] = COLOURS[label]
    if rng is not None:
        frame = np.clip(frame + rng.integers(-6, 7, frame.shape), 0, 255).astype(np.uint8)
    return frame


@pytest.fixture(scope='module')
def model_dir(tmp_path_factory):
    """A folder with a real image category classifier trained on noisy plain-colour frames."""
    rng = np.random.default_rng(0)
    labels = [lab for lab in COLOURS for _ in range(6)]
    frames = np.stack([_frame(lab, rng) for lab in labels])
    clf = ImageCategoryClassifier(ImageCategoryConfig(n_words=6, work_size=(16, 12),
                                                      iterations=200, kmeans_iterations=10))
    clf.fit(frames, labels)
    folder = tmp_path_factory.mktemp('model')
    clf.save(folder / 'image_category.npz')
    return folder


class EncoderHarness(Spinning):
    """The encoder node plus a test node publishing sensors and recording SDRs and records."""

    spin_timeout = 10.0

    def __init__(self, context, model_dir, **params):
        params.setdefault('model_dir', str(model_dir))
        params.setdefault('depth_wait', 0.3)
        params.setdefault('motion_source', 'odom')
        self.enc = NavEncoderNode(context=context, parameter_overrides=[
            Parameter(k, value=v) for k, v in params.items()])
        self.node = rclpy.create_node('encoder_test', context=context)
        self.sdrs, self.records = [], []
        self.node.create_subscription(topics.NAV_SDR.message_class(), topics.NAV_SDR.name,
                                      self.sdrs.append, topics.NAV_SDR.qos_profile())
        self.node.create_subscription(topics.NAV_RECORD.message_class(),
                                      topics.NAV_RECORD.name,
                                      lambda m: self.records.append(_record_dict(m)),
                                      topics.NAV_RECORD.qos_profile())
        self.pubs = {t.name: publisher(self.node, t)
                     for t in (topics.COLOR_IMAGE, topics.DEPTH_IMAGE, topics.ODOM)}
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.enc)
        self.executor.add_node(self.node)
        self.spin_until(lambda: all(p.get_subscription_count() for p in self.pubs.values())
                        and self.node.count_publishers(topics.NAV_RECORD.name))
        self.spin_for(0.3)

    def publish(self, t, label='open_door', depth=2.0, v=0.2, w=0.0, color=None, depth_img=None,
                skip_depth=False, color_encoding='rgb8'):
        stamp = ns_to_stamp(int(round(t * 1e9)))
        odom = Odometry()
        odom.header.stamp = stamp
        odom.twist.twist.linear.x, odom.twist.twist.angular.z = v, w
        self.pubs[topics.ODOM.name].publish(odom)
        frame = _frame(label) if color is None else color
        if color_encoding == 'rgb8':
            self.pubs[topics.COLOR_IMAGE.name].publish(array_to_image(frame, 'rgb8', stamp))
        else:
            self.pubs[topics.COLOR_IMAGE.name].publish(
                array_to_image(frame[:, :, 0], color_encoding, stamp))
        if not skip_depth:
            d = np.full((H, W), depth, np.float32) if depth_img is None else depth_img
            self.pubs[topics.DEPTH_IMAGE.name].publish(array_to_image(d, '32FC1', stamp))

    def close(self):
        self.executor.shutdown()
        self.enc.destroy_node()
        self.node.destroy_node()


def test_encoder_publishes_the_eq13_bits_of_a_sample(context, model_dir):
    h = EncoderHarness(context, model_dir)
    try:
        depth = np.full((H, W), 3.0, np.float32)
        depth[H // 2, W // 2] = 0.30                       # inside the central ROI: near
        depth[0, 0] = 0.05                                 # outside the ROI: ignored
        h.publish(0.0, label='closed_door', depth_img=depth, v=0.1, w=math.radians(10.0))
        h.spin_until(lambda: h.sdrs and h.records)
        bits, width = msg_to_sdr(h.sdrs[0])
        bearing = landmark_bearing(_frame('closed_door'), depth)   # the frame's landmark
        want = NavEncoder().encode('closed_door', 0.30, 0.1, math.radians(10.0), bearing)
        assert width == 1024
        assert bits.tolist() == want.tolist()
        assert bits[:3].tolist() == [2, 3, 4]              # category 2 shifted by 2
        assert 23 in bits                                  # the near bit
        rec = h.records[0]
        assert rec['bits'] == want.tolist() and rec['stamp_ns'] == 0
        assert rec['label'] == 'closed_door' and rec['category'] == 2 and rec['near']
        assert rec['min_depth_m'] == pytest.approx(0.30)
        assert rec['v_mps'] == pytest.approx(0.1) and not rec['v_clipped']
        # one sample per sample period: a frame 0.5 s later is not sampled, 1.0 s later is
        h.publish(0.5, label='open_door')
        h.publish(1.0, label='open_door', depth=2.0, v=0.2, w=0.0)
        h.spin_until(lambda: len(h.records) >= 2)
        h.spin_for(0.2)
        assert [r['stamp_ns'] for r in h.records] == [0, 1_000_000_000]
        bearing = landmark_bearing(_frame('open_door'), np.full((H, W), 2.0, np.float32))
        assert h.records[1]['bits'] == NavEncoder().encode(1, 2.0, 0.2, 0.0, bearing).tolist()
        assert not h.records[1]['near']
    finally:
        h.close()


def test_encoder_warns_on_bad_input_and_keeps_running(context, model_dir):
    h = EncoderHarness(context, model_dir)
    try:
        h.publish(0.0, color=np.zeros((H + 2, W, 3), np.uint8))      # wrong size
        h.publish(1.0, color_encoding='mono8')                       # wrong encoding
        h.spin_for(0.3)
        assert h.records == []
        assert h.enc.warnings.get('size') == 1 and h.enc.warnings.get('encoding') == 1
        h.publish(2.0, skip_depth=True)                              # depth frame missing
        h.spin_until(lambda: h.records)
        assert h.records[-1]['depth_missing'] and h.records[-1]['min_depth_m'] is None
        assert not h.records[-1]['near'] and h.enc.warnings.get('depth') == 1
        h.publish(3.0, v=0.9, w=-2.0)                                # out of range: clipped
        h.spin_until(lambda: len(h.records) == 2)
        rec = h.records[-1]
        assert rec['v_clipped'] and rec['w_clipped'] and h.enc.warnings.get('range') == 1
        assert rec['v_mps'] == pytest.approx(0.5) and rec['w_radps'] == pytest.approx(
            -math.radians(50.0))
        h.publish(3.0)                                               # duplicate stamps
        h.publish(2.5)                                               # out of order
        h.spin_for(0.3)
        assert len(h.records) == 2 and h.enc.warnings.get('stamp', 0) >= 3
        h.publish(4.0, label='background')                           # still running
        h.spin_until(lambda: len(h.records) == 3)
        assert h.records[-1]['label'] == 'background' and h.records[-1]['stamp_ns'] == 4 * 10**9
    finally:
        h.close()


def test_a_camera_faster_than_the_sample_period_leaves_nothing_behind(context, model_dir):
    """30 frames at 10 Hz with 1 Hz sampling: 3 samples, and every per-stamp buffer of the
    node stays bounded (a frame that is never sampled leaves nothing behind)."""
    from nav_htm.nav_htm_encoder_node import _BUFFER
    h = EncoderHarness(context, model_dir)
    try:
        for k in range(30):
            h.publish(k * 0.1)
            h.spin_for(0.02)
        h.spin_until(lambda: len(h.records) >= 3)
        h.spin_for(0.2)
        assert [r['stamp_ns'] for r in h.records] == [0, 10**9, 2 * 10**9]
        stamp_tables = {name: v for name, v in vars(h.enc).items()
                        if isinstance(v, dict) and v and all(isinstance(k, int) for k in v)}
        assert stamp_tables                       # the colour, depth and odometry buffers
        assert all(len(v) <= _BUFFER for v in stamp_tables.values()), \
            {name: len(v) for name, v in stamp_tables.items()}
    finally:
        h.close()


def test_encoder_refuses_to_start_without_a_classifier(context, tmp_path):
    with pytest.raises(ValueError, match='no image category classifier'):
        NavEncoderNode(context=context, parameter_overrides=[
            Parameter('model_dir', value=str(tmp_path))])
    (tmp_path / 'image_category.npz').write_bytes(b'not a model')
    with pytest.raises(ValueError, match='cannot load'):
        NavEncoderNode(context=context, parameter_overrides=[
            Parameter('model_dir', value=str(tmp_path))])
    assert (tmp_path / 'image_category.npz').read_bytes() == b'not a model'




# --- nav_htm ------------------------------------------------------------------------------------
def route():
    """A short corridor-like route: (category, min depth m, v m/s, w rad/s) per second."""
    turn = math.radians(20.0)
    return ([(0, 3.0, 0.2, 0.0)] * 6 + [(1, 2.0, 0.2, 0.0)] * 3 + [(2, 0.3, 0.0, 0.0)] * 2
            + [(2, 0.3, 0.0, turn)] * 3 + [(0, 3.0, 0.1, 0.0)] * 3)


@pytest.fixture(scope='module')
def nav_model_dir(tmp_path_factory):
    """A folder with a real small NavHTM trained on :func:`route`."""
    from nav_htm.model import NavHTM
    model = NavHTM(seed=0)
    model.train(route(), passes=3)
    folder = tmp_path_factory.mktemp('nav_model')
    model.save(folder)
    return folder


def _learned(model) -> dict:
    """The learned arrays of a NavHTM (SP permanences, TM segments and synapses)."""
    state = model.htm.get_state()
    return {k: state[k].copy() for k in ('sp/perm', 'tm/seg_cell', 'tm/seg_nsyn',
                                         'tm/syn_perm', 'tm/syn_pre')}


def _record(t, category, depth, v, w):
    from nav_htm.nav_htm_encoder_node import record_message
    return record_message({'stamp_ns': int(round(t * 1e9)), 'seq': int(t),
                           'category': category, 'min_depth_m': depth, 'v_mps': v,
                           'w_radps': w}, 1024)


def _record_dict(msg):
    """A NavRecord as the dict the JSON record was (None for a missing depth)."""
    from nav_htm.nav_htm_encoder_node import decode_record
    rec = decode_record(msg)
    if math.isnan(rec['min_depth_m']):
        rec['min_depth_m'] = None
    return rec


def _likelihood(msg):
    from nav_htm.nav_htm_node import anomaly_from_message
    return anomaly_from_message(msg)


class NavHarness(Spinning):
    """The Nav-HTM node plus a test node publishing records and recording its outputs."""

    spin_timeout = 10.0

    def __init__(self, context, model_dir, namespace='', **params):
        from nav_htm.nav_htm_node import NavHTMNode
        params.setdefault('model_dir', str(model_dir))
        params.setdefault('warm_up', False)
        self.nav = NavHTMNode(context=context, namespace=namespace, parameter_overrides=[
            Parameter(k, value=v) for k, v in params.items()])
        self.node = rclpy.create_node('nav_test', context=context, namespace=namespace)
        self.got = recorded(self.node, (topics.PREDICTED_CMD, topics.ANOMALY_LIKELIHOOD,
                                         topics.RETRIEVAL_EVENT, topics.CMD_VEL))
        self.pub = publisher(self.node, topics.NAV_RECORD)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.nav)
        self.executor.add_node(self.node)
        if self.nav.active:
            self.wait_matched()

    def wait_matched(self):
        self.spin_until(lambda: self.pub.get_subscription_count() > 0
                        and self.node.count_publishers(topics.PREDICTED_CMD.name))
        self.spin_for(0.3)

    @property
    def predictions(self):
        return self.got[topics.PREDICTED_CMD.name]

    def send(self, t, sample):
        n = len(self.predictions)
        self.pub.publish(_record(t, *sample))
        self.spin_until(lambda: len(self.predictions) > n)
        return self.predictions[-1]

    def call(self, srv_type, name, request):
        return self.call_service(self.node, srv_type, f'/nav_htm/{name}', request)

    def close(self):
        self.executor.shutdown()
        self.nav.destroy_node()
        self.node.destroy_node()


def test_nav_htm_predicts_what_the_model_predicts(context, nav_model_dir):
    from nav_htm.model import NavHTM
    reference = NavHTM.load(nav_model_dir)
    h = NavHarness(context, nav_model_dir)
    try:
        for k, sample in enumerate(route()[:8]):
            msg = h.send(float(k), sample)
            want = reference.step(*sample, learn=False)
            assert msg.header.stamp.sec == k
            assert (msg.twist.linear.x, msg.twist.angular.z) == pytest.approx(
                (want.v_mps, want.w_radps))
        h.spin_until(lambda: len(h.got[topics.ANOMALY_LIKELIHOOD.name]) == 8)
        likes = [_likelihood(m) for m in h.got[topics.ANOMALY_LIKELIHOOD.name]]
        assert [d['step'] for d in likes] == list(range(1, 9))
        assert h.got[topics.CMD_VEL.name] == []          # open loop: never drives
    finally:
        h.close()


def test_closed_loop_feeds_its_own_prediction_back_and_drives(context, nav_model_dir):
    h = NavHarness(context, nav_model_dir, closed_loop=True)
    try:
        first = h.send(0.0, route()[0])
        h.send(1.0, (0, 3.0, 0.45, -0.5))   # the sensors' motion is ignored from now on
        h.spin_until(lambda: len(h.got[topics.ANOMALY_LIKELIHOOD.name]) == 2)
        likes = [_likelihood(m) for m in h.got[topics.ANOMALY_LIKELIHOOD.name]]
        assert likes[0]['sent_v_mps'] == pytest.approx(route()[0][2])
        # the fed-back action is the first prediction (the model may replace it by the
        # remembered one, then input_* differ from sent_*)
        assert likes[1]['sent_v_mps'] == pytest.approx(first.twist.linear.x)
        assert likes[1]['sent_w_radps'] == pytest.approx(first.twist.angular.z)
        h.spin_until(lambda: len(h.got[topics.CMD_VEL.name]) == 2)
        assert [c.linear.x for c in h.got[topics.CMD_VEL.name]] == [
            p.twist.linear.x for p in h.predictions]
    finally:
        h.close()


def test_set_learning_freezes_the_model_and_save_writes_a_loadable_model(context, nav_model_dir,
                                                                        tmp_path):
    from std_srvs.srv import SetBool, Trigger
    from nav_htm.model import NavHTM
    h = NavHarness(context, nav_model_dir)
    try:
        before = _learned(h.nav.model)
        for k, sample in enumerate(route()[:5]):
            h.send(float(k), sample)
        after = _learned(h.nav.model)
        assert all(np.array_equal(before[k], after[k]) for k in before), 'learned while off'
        assert h.call(SetBool, 'set_learning', SetBool.Request(data=True)).success
        assert h.nav.get_parameter('learn').value is True
        for k, sample in enumerate(route()[5:], start=5):
            h.send(float(k), sample)
        learned = _learned(h.nav.model)
        assert not all(np.array_equal(after[k], learned[k]) for k in after), 'did not learn'
        assert h.call(SetBool, 'set_learning', SetBool.Request(data=False)).success
        h.send(100.0, route()[0])
        assert all(np.array_equal(learned[k], v) for k, v in _learned(h.nav.model).items())
        h.nav.set_parameters([Parameter('save_dir', value=str(tmp_path / 'saved'))])
        res = h.call(Trigger, 'save_model', Trigger.Request())
        assert res.success, res.message
        loaded = NavHTM.load(tmp_path / 'saved')
        assert all(np.array_equal(v, _learned(loaded)[k]) for k, v in learned.items())
        assert h.call(Trigger, 'reset', Trigger.Request()).success
        assert h.nav.model._step == 0
    finally:
        h.close()


def test_nav_htm_lifecycle_configure_refuses_then_loads_and_deactivate_stops(
        context, nav_model_dir, tmp_path):
    """autostart:=false: a folder that does not load fails configure (the node stays
    unconfigured, the folder untouched); the trained one configures; activate drives the
    closed loop; deactivate sends a zero Twist and the records after it are ignored."""
    bad = tmp_path / 'bad'
    bad.mkdir()
    (bad / 'nav_htm.json').write_text('{"kind": "something else"')
    h = NavHarness(context, bad, namespace='/managed', closed_loop=True, autostart=False)
    try:
        assert not h.change_state('/managed/nav_htm', 'configure')
        assert h.nav.lifecycle_state == 'unconfigured'
        assert sorted(p.name for p in bad.iterdir()) == ['nav_htm.json']
        assert 'cannot load the Nav-HTM model' in h.nav.diagnostics.core.level()[1]
        assert h.nav.set_parameters([Parameter('model_dir', value=str(nav_model_dir))])[
            0].successful
        assert h.change_state('/managed/nav_htm', 'configure')
        assert h.node.count_publishers(topics.CMD_VEL.name) == 0     # commands need activate
        assert h.change_state('/managed/nav_htm', 'activate')
        h.wait_matched()
        h.spin_until(lambda: h.node.count_publishers(topics.CMD_VEL.name) == 1)
        first = h.send(0.0, route()[0])
        h.spin_until(lambda: len(h.got[topics.CMD_VEL.name]) == 1)
        assert h.got[topics.CMD_VEL.name][0].linear.x == pytest.approx(first.twist.linear.x)
        assert h.change_state('/managed/nav_htm', 'deactivate')
        h.spin_until(lambda: len(h.got[topics.CMD_VEL.name]) == 2)
        stop = h.got[topics.CMD_VEL.name][-1]
        assert (stop.linear.x, stop.angular.z) == (0.0, 0.0)
        h.pub.publish(_record(1.0, *route()[1]))
        h.spin_for(0.3)
        assert len(h.predictions) == 1 and h.nav.steps == 1
        assert h.change_state('/managed/nav_htm', 'shutdown')
        assert h.nav.finalized and h.nav.model is None
    finally:
        h.close()


def test_nav_htm_refuses_a_bad_model_and_never_overwrites_it(context, tmp_path):
    from nav_htm.nav_htm_node import NavHTMNode
    bad = tmp_path / 'bad'
    bad.mkdir()
    (bad / 'nav_htm.json').write_text('{"kind": "something else"')
    stat = (bad / 'nav_htm.json').stat()
    with pytest.raises(ValueError, match='cannot load the Nav-HTM model'):
        NavHTMNode(context=context, parameter_overrides=[Parameter('model_dir',
                                                                   value=str(bad))])
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        p for p in (str(Path(__file__).resolve().parents[2]), os.environ.get('PYTHONPATH')) if p))
    proc = subprocess.run([sys.executable, '-c', 'import sys; from nav_htm.nav_htm_node '
                           'import main; sys.exit(main())', '--ros-args', '-p',
                           f'model_dir:={bad}'], capture_output=True, text=True, timeout=60,
                          env=env)
    assert proc.returncode == 1
    lines = [ln for ln in (proc.stdout + proc.stderr).splitlines() if ln.strip()]
    assert len(lines) == 1 and 'Cannot start' in lines[0] and 'Traceback' not in proc.stderr
    assert sorted(p.name for p in bad.iterdir()) == ['nav_htm.json']
    assert (bad / 'nav_htm.json').read_text() == '{"kind": "something else"'
    assert (bad / 'nav_htm.json').stat().st_mtime_ns == stat.st_mtime_ns


# --- nav_htm_composed: both nodes in one process, the record handed over in-process -----------
LABELS = ('background', 'open_door', 'closed_door')


@pytest.fixture(scope='module')
def pair_model_dir(tmp_path_factory, model_dir, nav_model_dir):
    """One folder with both models: the classifier (32x24) and the NavHTM of :func:`route`."""
    import shutil
    folder = tmp_path_factory.mktemp('pair_model')
    for src in (model_dir, nav_model_dir):
        for f in Path(src).iterdir():
            shutil.copy(f, folder / f.name)
    return folder


class PairHarness(Spinning):
    """Encoder + Nav-HTM node, either wired over the record topic (as two processes are) or
    composed (:func:`nav_htm.nav_htm_composed.compose`), plus a test node playing the robot."""

    spin_timeout = 10.0

    def __init__(self, context, folder, composed: bool, **nav_params):
        from nav_htm.nav_htm_composed import compose
        from nav_htm.nav_htm_node import NavHTMNode
        self.enc = NavEncoderNode(context=context, parameter_overrides=[
            Parameter(k, value=v) for k, v in (('model_dir', str(folder)),
                                               ('motion_source', 'odom'), ('depth_wait', 0.3))])
        nav_params.update(model_dir=str(folder), warm_up=False)
        self.nav = NavHTMNode(record_topic=not composed, context=context, parameter_overrides=[
            Parameter(k, value=v) for k, v in nav_params.items()])
        if composed:
            compose(self.enc, self.nav)
        self.node = rclpy.create_node('pair_test', context=context)
        watched = (topics.PREDICTED_CMD, topics.NAV_RECORD, topics.NAV_SDR,
                   topics.ANOMALY_LIKELIHOOD, topics.CMD_VEL)
        self.got = recorded(self.node, watched)
        self.pubs = {t.name: publisher(self.node, t) for t in (
            topics.COLOR_IMAGE, topics.DEPTH_IMAGE, topics.ODOM, topics.NAV_RECORD)}
        self.executor = SingleThreadedExecutor(context=context)
        for n in (self.enc, self.nav, self.node):
            self.executor.add_node(n)
        self.spin_until(lambda: all(self.pubs[t.name].get_subscription_count()
                                    for t in (topics.COLOR_IMAGE, topics.DEPTH_IMAGE,
                                              topics.ODOM))
                        and self.node.count_publishers(topics.PREDICTED_CMD.name)
                        and (composed or self.nav.records_matched))
        self.spin_for(0.3)

    def step(self, t, category, depth, v, w, wait_sdr=True):
        """One observation (lockstep): wait for its prediction, its record and its SDR."""
        n = len(self.got[topics.PREDICTED_CMD.name])
        stamp = ns_to_stamp(int(round(t * 1e9)))
        odom = Odometry()
        odom.header.stamp = stamp
        odom.twist.twist.linear.x, odom.twist.twist.angular.z = v, w
        self.pubs[topics.ODOM.name].publish(odom)
        self.pubs[topics.COLOR_IMAGE.name].publish(
            array_to_image(_frame(LABELS[category]), 'rgb8', stamp))
        self.pubs[topics.DEPTH_IMAGE.name].publish(
            array_to_image(np.full((H, W), depth, np.float32), '32FC1', stamp))
        self.spin_until(lambda: len(self.got[topics.PREDICTED_CMD.name]) > n
                        and len(self.got[topics.NAV_RECORD.name]) > n
                        and (len(self.got[topics.NAV_SDR.name]) > n or not wait_sdr))

    def outputs(self) -> dict:
        g = self.got
        return {
            'predictions': [(m.header.stamp.sec, m.twist.linear.x, m.twist.angular.z)
                            for m in g[topics.PREDICTED_CMD.name]],
            'records': [_record_dict(m) for m in g[topics.NAV_RECORD.name]],
            'sdrs': [msg_to_sdr(m)[0].tolist() for m in g[topics.NAV_SDR.name]],
            'likelihoods': [_likelihood(m) for m in g[topics.ANOMALY_LIKELIHOOD.name]],
            'cmd_vel': [(m.linear.x, m.angular.z) for m in g[topics.CMD_VEL.name]]}

    def close(self):
        self.executor.shutdown()
        for n in (self.enc, self.nav, self.node):
            n.destroy_node()


def _pair_run(context, folder, composed, samples, **nav_params):
    h = PairHarness(context, folder, composed, **nav_params)
    try:
        for k, sample in enumerate(samples):
            h.step(float(k), *sample)
        h.spin_until(lambda: len(h.got[topics.ANOMALY_LIKELIHOOD.name]) == len(samples))
        h.spin_for(0.2)
        return h.outputs(), h
    finally:
        h.close()


@pytest.mark.parametrize('closed_loop', [False, True])
def test_composed_pair_predicts_what_the_two_nodes_predict(context, pair_model_dir,
                                                           closed_loop):
    from nav_htm.model import NavHTM
    samples = route()
    apart, _ = _pair_run(context, pair_model_dir, False, samples, closed_loop=closed_loop)
    together, h = _pair_run(context, pair_model_dir, True, samples, closed_loop=closed_loop)
    assert len(together['predictions']) == len(samples)
    assert together == apart            # predictions, records, SDRs, likelihoods, /cmd_vel
    assert h.enc.sink is not None and h.nav._record_sub is None
    assert h.nav.steps == h.enc.samples == len(samples)
    # the composed pair is the model on the encoder's records (the hand-off lost nothing)
    reference = NavHTM.load(pair_model_dir)
    fed = None
    for rec, like, (sec, v, w) in zip(together['records'], together['likelihoods'],
                                      together['predictions']):
        depth = math.nan if rec['min_depth_m'] is None else rec['min_depth_m']
        v_in, w_in = fed if fed is not None else (rec['v_mps'], rec['w_radps'])
        assert (like['sent_v_mps'], like['sent_w_radps']) == (v_in, w_in)
        bearing = reference.encoder.decode_bearing(rec['bits'])   # as the node reads it
        want = reference.step(rec['category'], depth, v_in, w_in, bearing)
        assert sec * 10**9 == rec['stamp_ns'] and (v, w) == (want.v_mps, want.w_radps)
        if closed_loop:
            fed = (v, w)
    assert [r['category'] for r in together['records']] == [s[0] for s in samples]
    assert (together['cmd_vel'] == [p[1:] for p in together['predictions']]) == closed_loop


def test_composed_nav_node_reads_no_record_topic(context, pair_model_dir):
    from nav_htm.nav_htm_composed import compose
    from nav_htm.nav_htm_node import NavHTMNode
    h = PairHarness(context, pair_model_dir, True)
    try:
        h.step(0.0, *route()[0])
        # a record from elsewhere is not stepped (the encoder's own would be stepped twice)
        h.pubs[topics.NAV_RECORD.name].publish(topics.NAV_RECORD.message_class()(
            data=_record(5.0, *route()[1])))
        h.spin_for(0.3)
        assert len(h.got[topics.PREDICTED_CMD.name]) == 1 and h.nav.steps == 1
        h.step(1.0, *route()[1])
        assert len(h.got[topics.PREDICTED_CMD.name]) == 2 and h.nav.steps == 2
        other = NavHTMNode(context=context, parameter_overrides=[
            Parameter('model_dir', value=str(pair_model_dir)), Parameter('warm_up', value=False)])
        try:
            with pytest.raises(ValueError, match='must not subscribe'):
                compose(h.enc, other)
        finally:
            other.destroy_node()
    finally:
        h.close()


def test_topics_without_subscribers_are_skipped_and_a_late_subscriber_gets_them(
        context, pair_model_dir):
    """The encoder and the Nav-HTM node build no message for a topic nobody subscribes
    (nothing would be sent): the step still happens, and a subscriber that comes later gets
    the next samples' messages."""
    h = PairHarness(context, pair_model_dir, True)
    try:
        h.step(0.0, *route()[0])
        late = rclpy.create_node('late_listener', context=context)
        h.executor.add_node(late)
        sdrs, likes = [], []
        late.create_subscription(topics.NAV_SDR.message_class(), topics.NAV_SDR.name,
                                 sdrs.append, topics.NAV_SDR.qos_profile())
        late.create_subscription(topics.ANOMALY_LIKELIHOOD.message_class(),
                                 topics.ANOMALY_LIKELIHOOD.name, likes.append,
                                 topics.ANOMALY_LIKELIHOOD.qos_profile())
        h.spin_until(lambda: h.enc._sdr_pub.get_subscription_count() == 2
                     and h.nav._lik_pub.get_subscription_count() == 2)
        h.node.destroy_subscription(next(s for s in h.node.subscriptions
                                         if s.topic_name == topics.NAV_SDR.path))
        h.spin_until(lambda: h.enc._sdr_pub.get_subscription_count() == 1)
        h.step(1.0, *route()[1], wait_sdr=False)
        h.spin_until(lambda: sdrs and len(likes) == 1)
        assert msg_to_sdr(sdrs[0])[0].tolist() == h.outputs()['records'][1]['bits']
        assert _likelihood(likes[0])['step'] == 2
        late.destroy_node()
        h.spin_until(lambda: h.enc._sdr_pub.get_subscription_count() == 0)
        n = len(h.got[topics.NAV_SDR.name])
        h.step(2.0, *route()[2], wait_sdr=False)   # nobody subscribes the SDR: still a step
        h.spin_for(0.2)
        assert h.enc.samples == h.nav.steps == 3 and len(h.got[topics.NAV_SDR.name]) == n
    finally:
        h.close()


def test_composed_process_refuses_a_bad_model_in_one_line(tmp_path, model_dir):
    """nav_htm_composed (as a process) with a folder holding only the classifier: the
    encoder starts, the Nav-HTM node refuses, one FATAL line, exit 1, no traceback."""
    import shutil
    shutil.copy(Path(model_dir) / 'image_category.npz', tmp_path / 'image_category.npz')
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        p for p in (str(Path(__file__).resolve().parents[2]), os.environ.get('PYTHONPATH')) if p))
    proc = subprocess.run([sys.executable, '-c', 'import sys; from nav_htm.nav_htm_composed '
                           'import main; sys.exit(main())', '--ros-args', '-p',
                           f'model_dir:={tmp_path}'], capture_output=True, text=True,
                          timeout=120, env=env)
    assert proc.returncode == 1
    fatal = [ln for ln in (proc.stdout + proc.stderr).splitlines() if 'FATAL' in ln]
    assert len(fatal) == 1 and 'Cannot start' in fatal[0] and 'Nav-HTM model' in fatal[0]
    assert 'Traceback' not in proc.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ['image_category.npz']
