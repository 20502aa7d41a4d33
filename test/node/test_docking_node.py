"""docking node in-process (one Context per test) with the real DockingAgent.

Bad input (no landmark, wrong size or encoding, NaN) gives a STOP and a warning and the node
stays up; an unloadable model is refused and left as it was; the two modes feed the motor
module the inputs of section 4.2.2; learning is switched by parameter and service.
"""
import hashlib
import math
from pathlib import Path

import numpy as np
import pytest

rclpy = pytest.importorskip('rclpy')

from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from std_srvs.srv import SetBool, Trigger  # noqa: E402

from docking_predictor.agent import AgentMeta, DockingAgent  # noqa: E402
from docking_predictor.docking_node import (DockingNode, decision_velocity,  # noqa: E402
                                            estimate_from_message,
                                            main, reward_from_state)
from docking_predictor.synthetic_landmark import CameraPose, render  # noqa: E402
from docking_predictor.params import ElmanParams  # noqa: E402
from spinning import publisher, recorded, Spinning  # noqa: E402  (test/node helper)
from sensorimotor_common import topics  # noqa: E402
from sensorimotor_common.conversions import array_to_image, ns_to_stamp  # noqa: E402

PERIOD_NS = 300_000_000
# frames along an approach: the landmark seen from 0.9 m to 0.6 m, drifting to the right
POSES = [CameraPose.facing(0.9 - 0.05 * k, 0.04 * k, 0.05) for k in range(6)]


@pytest.fixture(scope='module')
def frames():
    return [render(p, supersample=1) for p in POSES]


@pytest.fixture(scope='module')
def model_dir(tmp_path_factory):
    """A small real model: Elman without the skip (its prediction differs from the percept),
    random actor weights (direction and torso depend on the input), grasp unit held off."""
    path = tmp_path_factory.mktemp('model')
    agent = DockingAgent.create(AgentMeta(max_bridge_frames=1),
                                ElmanParams(n_hidden=40, residual=False, input_init=0.5),
                                seed=3)
    rng = np.random.default_rng(3)
    agent.cacla.w_actor[:2] = rng.normal(0.0, 3.0, agent.cacla.w_actor[:2].shape)
    agent.cacla.w_actor[2] = -20.0
    agent.save(str(path))
    return path


def tree_digest(folder: Path) -> str:
    h = hashlib.sha256()
    for f in sorted(folder.rglob('*')):
        h.update(str(f.relative_to(folder)).encode())
        if f.is_file():
            h.update(f.read_bytes())
    return h.hexdigest()


class Rig(Spinning):
    """The docking node plus a test node that sends frames and records what comes back."""

    spin_timeout = 10.0
    client_node = property(lambda self: self.peer)

    def __init__(self, context, model_dir, namespace='', **params):
        params = {'model_dir': str(model_dir), **params}
        self.node = DockingNode(context=context, namespace=namespace, parameter_overrides=[
            Parameter(k, value=v) for k, v in params.items()])
        self.peer = rclpy.create_node('docking_test_peer', context=context,
                                      namespace=namespace)
        got = recorded(self.peer, (topics.CMD_VEL, topics.GRASP, topics.DOCKING_ESTIMATE))
        self.got = {'cmd': got[topics.CMD_VEL.name], 'grasp': got[topics.GRASP.name],
                    'estimate': got[topics.DOCKING_ESTIMATE.name]}
        self.image_pub = publisher(self.peer, topics.HEAD_IMAGE)
        self.state_pub = publisher(self.peer, topics.DOCKING_STATE)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        self.executor.add_node(self.peer)
        self.stamp = 0
        if self.node.active:
            self.wait_matched()

    def wait_matched(self):
        self.spin_until(lambda: self.image_pub.get_subscription_count() > 0
                        and self.peer.count_publishers(topics.CMD_VEL.name) > 0, 10.0)

    def send(self, image, encoding='rgb8', state=None):
        """One frame (and the state of its step); wait for the answer; (Twist, estimate)."""
        n = len(self.got['estimate'])
        msg = array_to_image(np.ascontiguousarray(image), encoding, ns_to_stamp(self.stamp),
                             'head_camera_optical_frame')
        if state is not None:
            msg_state = topics.DOCKING_STATE.message_class()(has_image=True, **state)
            msg_state.header.stamp = msg_state.image_stamp = ns_to_stamp(self.stamp)
            self.state_pub.publish(msg_state)
        self.image_pub.publish(msg)
        self.stamp += PERIOD_NS
        self.spin_until(lambda: len(self.got['estimate']) > n
                        and len(self.got['cmd']) >= len(self.got['estimate']))
        return self.got['cmd'][-1], estimate_from_message(self.got['estimate'][-1])

    def call(self, srv_type, name, request):
        return self.call_service(self.peer, srv_type, name, request)

    def close(self):
        self.executor.shutdown()
        self.node.destroy_node()
        self.peer.destroy_node()


def is_stop(twist) -> bool:
    return (twist.linear.x, twist.linear.y, twist.angular.z) == (0.0, 0.0, 0.0)


def test_reward_and_velocity_mapping():
    assert reward_from_state({'grasp_executed': True, 'in_stopping_area': True,
                              'grasp_reached': True}) == (1.0, True)
    assert reward_from_state({'grasp_executed': True, 'in_stopping_area': False,
                              'grasp_reached': True}) == (0.0, True)
    assert reward_from_state({'collision': True}) == (0.0, True)
    assert reward_from_state({'halted': True}) == (0.0, False)
    vx, vy, wz = decision_velocity(math.pi / 2, 0.5, 0.06)
    assert (vx, vy, wz) == pytest.approx((0.0, 0.05, 0.2))


def test_no_landmark_stops_with_a_warning(context, model_dir, frames, capfd):
    rig = Rig(context, model_dir, mode='predictive')
    try:
        blank = np.full((240, 320, 3), 128, np.uint8)
        twist, est = rig.send(blank)                      # first frame: nothing to bridge
        assert is_stop(twist) and est['stop_reason'] == 'not_seen' and not est['seen']
        assert est['percept'] is None
        twist, est = rig.send(frames[0])
        assert not is_stop(twist) and est['seen'] and est['stop_reason'] == ''
        twist, est = rig.send(blank)                      # bridged by the prediction once
        assert not is_stop(twist) and est['stop_reason'] == '' and not est['seen']
        twist, est = rig.send(blank)                      # then the robot stops
        assert is_stop(twist) and est['stop_reason'] == 'not_seen'
        assert rig.node.warnings['not_seen'] == 2
        captured = capfd.readouterr()
        assert (captured.out + captured.err).count('No landmark in the frame') == 1  # throttled
        assert rig.node.frames == 4 and len(rig.got['cmd']) == 4   # each frame answered once
        assert rig.got['grasp'] == []
    finally:
        rig.close()


def test_wrong_size_or_encoding_stops_and_the_node_stays_up(context, model_dir, frames):
    rig = Rig(context, model_dir, mode='reactive')
    try:
        twist, est = rig.send(frames[0])
        assert not is_stop(twist)
        for image, encoding in ((frames[0][:120, :160], 'rgb8'),       # QQVGA
                                (frames[0], 'bgr8'),
                                (frames[0][:, :, 0].copy(), 'mono8')):
            twist, est = rig.send(image, encoding)
            assert is_stop(twist) and est['stop_reason'] == 'bad_frame'
        assert rig.node.warnings['frame'] == 3
        twist, est = rig.send(frames[1])
        assert not is_stop(twist) and est['stop_reason'] == ''
        assert rig.node.frames == 5
    finally:
        rig.close()


def test_nan_in_the_motor_module_stops_the_robot(context, model_dir, frames):
    rig = Rig(context, model_dir, mode='reactive')
    try:
        assert not is_stop(rig.send(frames[0])[0])
        rig.node.agent.cacla.w_actor[0, :] = np.nan        # the actor's direction row
        twist, est = rig.send(frames[1])
        assert is_stop(twist) and est['stop_reason'] == 'nan'
        assert rig.node.warnings['nan'] == 1
        assert est['percept'] is not None                    # the percept is still reported
    finally:
        rig.close()


def test_bad_model_is_refused_and_left_untouched(context, model_dir, tmp_path, capfd):
    bad = tmp_path / 'bad'
    bad.mkdir()
    for f in Path(model_dir).iterdir():
        (bad / f.name).write_bytes(f.read_bytes())
    cacla = next(bad.glob('cacla-*.npz'))
    cacla.write_bytes(cacla.read_bytes()[:100])            # truncated weights
    before = tree_digest(bad)
    with pytest.raises(ValueError, match='cannot load the docking model'):
        DockingNode(context=context, parameter_overrides=[
            Parameter('model_dir', value=str(bad))])
    with pytest.raises(ValueError, match='does not exist'):
        DockingNode(context=context, parameter_overrides=[
            Parameter('model_dir', value=str(tmp_path / 'missing'))])
    assert tree_digest(bad) == before
    capfd.readouterr()
    assert main(['docking', '--ros-args', '-p', f'model_dir:={bad}']) == 1
    err = capfd.readouterr()
    lines = [ln for ln in (err.out + err.err).splitlines() if ln.strip()]
    assert len(lines) == 1 and 'Cannot start: cannot load the docking model' in lines[0]
    assert tree_digest(bad) == before


def test_lifecycle_bad_model_then_good_activate_answers_deactivate_stops(
        context, model_dir, frames, tmp_path):
    """autostart:=false: configure refuses a missing folder (the node stays unconfigured and
    alive), configures with the real one, answers frames only while active, and deactivate
    sends the STOP command and removes /cmd_vel."""
    rig = Rig(context, tmp_path / 'missing', namespace='/managed', autostart=False,
              warm_up=False)
    try:
        assert not rig.change_state('/managed/docking', 'configure')
        assert rig.node.lifecycle_state == 'unconfigured' and rig.node.agent is None
        assert not (tmp_path / 'missing').exists()
        assert rig.node.set_parameters([Parameter('model_dir', value=str(model_dir))])[
            0].successful
        assert rig.change_state('/managed/docking', 'configure')
        image = array_to_image(frames[0], 'rgb8', ns_to_stamp(0), 'head_camera_optical_frame')
        rig.spin_until(lambda: rig.image_pub.get_subscription_count() > 0)
        rig.image_pub.publish(image)
        rig.spin_for(0.3)
        assert rig.got['estimate'] == [] and rig.node.frames == 0     # inactive: no answer
        assert rig.change_state('/managed/docking', 'activate')
        rig.wait_matched()
        rig.send(frames[0])
        n = len(rig.got['cmd'])
        assert rig.change_state('/managed/docking', 'deactivate')
        rig.spin_until(lambda: len(rig.got['cmd']) == n + 1)
        assert is_stop(rig.got['cmd'][-1])
        rig.spin_until(lambda: rig.peer.count_publishers(topics.CMD_VEL.name) == 0)
        assert rig.node.frames == 1
    finally:
        rig.close()


def test_modes_feed_the_motor_module_as_in_section_4_2_2(context, model_dir, frames):
    expected = {}
    for mode in ('predictive', 'reactive'):
        agent = DockingAgent.load(str(model_dir))
        expected[mode] = [agent.step(f, predictive=(mode == 'predictive')) for f in frames]
    for mode in ('predictive', 'reactive'):
        rig = Rig(context, model_dir, mode=mode)
        try:
            for frame, want in zip(frames, expected[mode]):
                twist, est = rig.send(frame)
                assert (twist.linear.x, twist.linear.y, twist.angular.z) == pytest.approx(
                    decision_velocity(want.direction, want.speed, want.turn), abs=1e-9)
                assert est['percept'] == pytest.approx(list(want.percept))
                assert est['predicted'] == pytest.approx(list(want.predicted))
        finally:
            rig.close()
    # the two modes really differ on these frames (the prediction is not the percept)
    dirs = {m: np.array([d.direction for d in expected[m]]) for m in expected}
    assert np.max(np.abs(dirs['predictive'] - dirs['reactive'])) > 1e-3


def test_learning_toggle_and_reset_and_save(context, model_dir, frames, tmp_path):
    docked = {'grasp_executed': True, 'in_stopping_area': True, 'grasp_reached': True,
              'collision': False}
    walking = {'grasp_executed': False, 'collision': False}
    rig = Rig(context, model_dir, mode='predictive', save_dir=str(tmp_path / 'saved'))
    try:
        v0 = rig.node.agent.cacla.v.copy()
        rig.send(frames[0], state=walking)
        rig.send(frames[1], state=docked)                  # learning off: no update
        assert np.array_equal(rig.node.agent.cacla.v, v0)
        reply = rig.call(SetBool, '/docking/set_learning', SetBool.Request(data=True))
        assert reply.success and rig.node.learning
        assert rig.node.get_parameter('learning').value is True
        rig.spin_until(lambda: rig.state_pub.get_subscription_count() > 0)
        rig.send(frames[2], state=walking)
        rig.send(frames[3], state=docked)                  # terminal reward 1: the critic moves
        assert not np.array_equal(rig.node.agent.cacla.v, v0)
        v1 = rig.node.agent.cacla.v.copy()
        rig.node.set_parameters([Parameter('learning', value=False)])
        assert not rig.node.learning
        rig.send(frames[4], state=docked)
        assert np.array_equal(rig.node.agent.cacla.v, v1)
        # ~/reset clears the Elman context: the next prediction equals a fresh agent's
        assert rig.call(Trigger, '/docking/reset', Trigger.Request()).success
        fresh = DockingAgent.load(str(model_dir)).step(frames[0], predictive=True)
        _, est = rig.send(frames[0])
        assert est['predicted'] == pytest.approx(list(fresh.predicted))
        before = tree_digest(Path(model_dir))
        reply = rig.call(Trigger, '/docking/save_model', Trigger.Request())
        assert reply.success, reply.message
        saved = DockingAgent.load(str(tmp_path / 'saved'))
        assert np.array_equal(saved.cacla.v, v1)
        assert tree_digest(Path(model_dir)) == before      # model_dir itself is not written
    finally:
        rig.close()


@pytest.mark.parametrize('hold', [True, False])
def test_grasp_is_held_until_the_next_trial(context, model_dir, frames, hold):
    rig = Rig(context, model_dir, mode='predictive', hold_grasp=hold)
    try:
        w = rig.node.agent.cacla.w_actor
        w[2] = 20.0                                          # the grasp unit fires
        twist, est = rig.send(frames[0])
        assert is_stop(twist) and est['command']['grasp'] and est['stop_reason'] == 'grasp'
        rig.spin_until(lambda: len(rig.got['grasp']) == 1)
        assert rig.got['grasp'][0].data is True
        w[2] = -20.0                                         # ... and no longer
        twist, est = rig.send(frames[1])
        assert est['grasp_held'] is hold and est['command']['grasp'] is hold
        assert is_stop(twist) is hold
        assert est['percept'] is not None                    # still perceiving (Fig. 5)
        assert rig.call(Trigger, '/docking/reset', Trigger.Request()).success
        twist, est = rig.send(frames[2])                     # a new trial walks again
        assert not is_stop(twist) and not est['grasp_held'] and not est['command']['grasp']
        rig.spin_for(0.1)
        assert len(rig.got['grasp']) == (2 if hold else 1)
    finally:
        rig.close()


def test_after_reset_old_frames_stop_until_the_announced_trial_start(context, model_dir,
                                                                     frames):
    rig = Rig(context, model_dir, mode='predictive', hold_grasp=True, await_trial_start=True)
    info_pub = rig.peer.create_publisher(topics.WORLD_INFO.message_class(),
                                         topics.WORLD_INFO.name, topics.WORLD_INFO.qos_profile())

    def announce(resets, start_ns):
        info = topics.WORLD_INFO.message_class()(world='docking', resets=resets)
        info.header.stamp = ns_to_stamp(start_ns)
        info_pub.publish(info)
        rig.spin_until(lambda: rig.node._bridge_resets == resets)
    try:
        announce(0, 0)
        w = rig.node.agent.cacla.w_actor
        w[2] = 20.0                                          # the old trial ends grasping
        twist, est = rig.send(frames[0])
        assert est['stop_reason'] == 'grasp'
        assert rig.call(Trigger, '/docking/reset', Trigger.Request()).success
        # a frame of the old trial arrives after the reset: STOP, the agent untouched
        context_before = rig.node.agent.elman.context.copy()
        twist, est = rig.send(frames[1])
        assert is_stop(twist) and est['stop_reason'] == 'awaiting_trial'
        assert not est['command']['grasp'] and est['percept'] is None
        np.testing.assert_array_equal(rig.node.agent.elman.context, context_before)
        # the bridge announces the new trial; its first frame starts it: walking, no grasp
        w[2] = -20.0
        announce(1, rig.stamp)
        twist, est = rig.send(frames[2])
        assert not is_stop(twist) and est['stop_reason'] == '' and not est['grasp_held']
        assert est['trial'] == 2
    finally:
        rig.close()
