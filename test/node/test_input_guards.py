"""Hostile input to the running nodes, in-process (one Context per test).

A node is never killed by one message (every field of a record is checked before use), never
stalled by one stamp (stamps far from the node's clock are rejected and never adopted;
``~/reset`` forgets the last stamps), and refuses a misspelt parameter name or a value its
spec rejects at start, with the names it knows.
"""
import json
import time

import pytest

rclpy = pytest.importorskip('rclpy')

from rclpy.parameter import Parameter  # noqa: E402
from std_srvs.srv import Trigger  # noqa: E402

from sensorimotor_common import topics  # noqa: E402
import test_nav_nodes  # noqa: E402  (its fixtures and harnesses)
from test_nav_nodes import EncoderHarness, NavHarness, route  # noqa: E402

model_dir = test_nav_nodes.model_dir            # the module's fixtures, shared here
nav_model_dir = test_nav_nodes.nav_model_dir

WALL_NS = time.time_ns()

# (what it is, the record text) -- every one of them must be dropped with a warning
MALFORMED_RECORDS = [
    ('not JSON', '{"stamp_ns": 1'),
    ('a JSON list', '[1, 2, 3]'),
    ('a JSON number', '17'),
    ('null', 'null'),
    ('deep nesting', '[' * 100000 + ']' * 100000),
    ('stamp_ns missing', {'category': 0, 'v_mps': 0.1, 'w_radps': 0.0}),
    ('stamp_ns a string', {'stamp_ns': '12'}),
    ('stamp_ns null', {'stamp_ns': None}),
    ('stamp_ns 1e30', {'stamp_ns': 1e30}),
    ('stamp_ns 10**30', {'stamp_ns': 10 ** 30}),
    ('stamp_ns negative', {'stamp_ns': -5}),
    ('stamp_ns a float', {'stamp_ns': 5.5e9}),
    ('stamp_ns true', {'stamp_ns': True}),
    ('category a list', {'category': [1]}),
    ('category null', {'category': None}),
    ('category a string', {'category': 'door'}),
    ('category 1e30', {'category': 1e30}),
    ('category 10**30', {'category': 10 ** 30}),
    ('category negative', {'category': -1}),
    ('category too large', {'category': 999}),
    ('v_mps Infinity', 'Infinity'),
    ('v_mps NaN', 'NaN'),
    ('v_mps a list', {'v_mps': [0.1]}),
    ('w_radps null', {'w_radps': None}),
    ('min_depth_m a string', {'min_depth_m': 'far'}),
    ('min_depth_m a dict', {'min_depth_m': {'m': 1}}),
    ('bits out of range', {'bits': [5, 99999]}),
    ('bits not numbers', {'bits': ['a']}),
    ('bits oversized', {'bits': list(range(5000))}),
]


def _bad_record_text(k, what, body):
    good = {'stamp_ns': (k + 1) * 10 ** 9, 'seq': k, 'category': 0, 'min_depth_m': 3.0,
            'v_mps': 0.2, 'w_radps': 0.0}
    if isinstance(body, str) and body in ('Infinity', 'NaN'):
        return json.dumps(good).replace('"v_mps": 0.2', f'"v_mps": {body}')
    if isinstance(body, str):
        return body
    rec = dict(good)
    rec.update(body)
    if what == 'stamp_ns missing':
        del rec['stamp_ns']
    return json.dumps(rec)


def test_no_malformed_record_kills_nav_htm_and_it_serves_good_ones_after(context,
                                                                         nav_model_dir):
    h = NavHarness(context, nav_model_dir)
    try:
        first = h.send(0.0, route()[0])
        assert first.header.stamp.sec == 0
        for k, (what, body) in enumerate(MALFORMED_RECORDS):
            h.pub.publish(topics.NAV_RECORD.message_class()(data=_bad_record_text(k, what,
                                                                                  body)))
            h.spin_for(0.05)
        h.spin_for(0.5)
        assert len(h.predictions) == 1, 'a malformed record was used'
        bad = sum(v for k, v in h.nav.warnings.items() if k.startswith('bad '))
        assert bad == len(MALFORMED_RECORDS)
        later = h.send(100.0, route()[1])            # alive, and serving
        assert later.header.stamp.sec == 100 and h.nav.steps == 2
    finally:
        h.close()


def test_a_far_future_stamp_never_stalls_nav_htm_and_reset_forgets_the_last(context,
                                                                             nav_model_dir):
    h = NavHarness(context, nav_model_dir)
    try:
        h.send(1.0, route()[0])
        text = json.dumps({'stamp_ns': 9 * 10 ** 18, 'category': 0, 'min_depth_m': 3.0,
                           'v_mps': 0.2, 'w_radps': 0.0})
        h.pub.publish(topics.NAV_RECORD.message_class()(data=text))
        h.spin_for(0.3)
        assert len(h.predictions) == 1 and h.nav.warnings.get('stamp_clock') == 1
        assert h.send(2.0, route()[1]).header.stamp.sec == 2     # not stalled
        assert h.send(10.0, route()[2]).header.stamp.sec == 10
        assert h.call(Trigger, 'reset', Trigger.Request()).success
        assert h.send(5.0, route()[3]).header.stamp.sec == 5     # reset: an earlier stamp
    finally:
        h.close()


def test_a_far_future_colour_frame_never_stalls_the_encoder(context, model_dir):
    h = EncoderHarness(context, model_dir)
    try:
        h.publish(1.0)
        h.spin_until(lambda: len(h.records) == 1)
        future = (WALL_NS + 10 ** 15) * 1e-9            # 11.6 days ahead of the clock
        h.publish(future)
        h.spin_for(0.5)
        assert len(h.records) == 1 and h.enc.warnings.get('stamp_clock', 0) >= 1
        h.publish(2.0)                                    # the stream goes on
        h.spin_until(lambda: len(h.records) == 2)
        h.publish(3.0)
        h.spin_until(lambda: len(h.records) == 3)
        assert [r['stamp_ns'] for r in h.records] == [1 * 10 ** 9, 2 * 10 ** 9, 3 * 10 ** 9]
    finally:
        h.close()


def test_a_misspelt_parameter_is_refused_with_the_known_names(context, model_dir):
    from nav_htm.encoder_node import NavEncoderNode
    with pytest.raises(ValueError) as err:
        NavEncoderNode(context=context, parameter_overrides=[
            Parameter('model_dir', value=str(model_dir)), Parameter('sample_perod', value=2.0)])
    text = str(err.value)
    assert 'sample_perod' in text and 'sample_period' in text and 'motion_source' in text


def test_a_start_pose_that_is_not_three_numbers_is_refused_at_start(context):
    pytest.importorskip('pybullet')
    from sim_bridge.bridge_node import BridgeNode
    with pytest.raises(ValueError, match='start_pose'):
        BridgeNode(context=context, parameter_overrides=[
            Parameter('world', value='docking'), Parameter('start_pose', value='a,b,c'),
            Parameter('image_width', value=80), Parameter('image_height', value=60)])


def test_a_bad_start_pose_set_while_running_is_refused(context):
    pytest.importorskip('pybullet')
    from sim_bridge.bridge_node import BridgeNode
    bridge = BridgeNode(context=context, parameter_overrides=[
        Parameter('world', value='docking'), Parameter('image_width', value=80),
        Parameter('image_height', value=60)])
    try:
        result = bridge.set_parameters([Parameter('start_pose', value='1, 2')])[0]
        assert not result.successful and 'start_pose' in result.reason
        assert bridge.set_parameters([Parameter('start_pose', value='0.5, 0, 0.1')])[0] \
            .successful
    finally:
        bridge.destroy_node()


def test_a_huge_finite_command_never_stalls_the_lockstep_bridge(context):
    """1e308 m/s is finite, but the walk mapping overflows: the bridge stops the robot and
    steps on, instead of failing inside the step (and waiting lockstep_timeout)."""
    pytest.importorskip('pybullet')
    from geometry_msgs.msg import Twist
    import test_bridge_reset
    g = test_bridge_reset._docking(context)
    try:
        msg = Twist()
        msg.linear.x = msg.linear.y = 1e308
        n = g.count(topics.DOCKING_STATE)
        g.cmd.publish(msg)
        g.spin_until(lambda: g.count(topics.DOCKING_STATE) > n, timeout=10.0)
        assert g.states[-1]['applied']['speed'] == 0.0        # stopped, not walking at 1e308
        assert g.step(0.05)['time'] > 0
    finally:
        g.close()


def test_on_sim_time_a_far_future_frame_never_stalls_the_encoder(context, model_dir):
    """As with the bridge running: /clock drives the node; a frame stamped an hour ahead of
    the sim clock is dropped, the stream goes on."""
    from rosgraph_msgs.msg import Clock
    h = EncoderHarness(context, model_dir, use_sim_time=True)
    try:
        clock = h.node.create_publisher(Clock, topics.CLOCK.name, topics.CLOCK.qos_profile())
        h.spin_until(lambda: clock.get_subscription_count() > 0)

        def tick(t):
            clock.publish(Clock(clock=topics_stamp(t)))
            h.spin_for(0.05)

        tick(1.0)
        h.publish(1.0)
        h.spin_until(lambda: len(h.records) == 1)
        h.publish(3601.0)                                 # an hour ahead of the sim clock
        h.spin_for(0.3)
        assert len(h.records) == 1 and h.enc.warnings.get('stamp_clock', 0) >= 1
        for t in (2.0, 3.0):
            tick(t)
            h.publish(t)
            h.spin_until(lambda: h.records[-1]['stamp_ns'] == int(t * 1e9))
    finally:
        h.close()


def topics_stamp(t):
    from sensorimotor_common.conversions import ns_to_stamp
    return ns_to_stamp(int(round(t * 1e9)))
