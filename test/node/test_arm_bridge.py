"""sim_bridge world:=arm in-process (one Context per test): the stamped lockstep rule, the
messages, bad input, realtime, and the arm_guide node answering each observation once."""
import math

import pytest

rclpy = pytest.importorskip('rclpy')
pytest.importorskip('pybullet')
pytest.importorskip('sensorimotor_interfaces.msg')

from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402

from spinning import BridgeHarness, recorded, Spinning  # noqa: E402  (test/node helper)
from sensorimotor_common import topics  # noqa: E402
from sensorimotor_common.conversions import stamp_to_ns  # noqa: E402
from sim_bridge import arm_io  # noqa: E402
from sim_bridge.worlds.arm_model import (FORCE, JOINT_NAMES, MUSCLE_NAMES, POSITION,  # noqa
                                         HandGuidance, MuscleCommand)

PERIOD_NS = 20_000_000
BL = MUSCLE_NAMES.index('biceps_longus')


class Harness(BridgeHarness):
    """The arm bridge plus a test node that records the arm topics and commands the arm."""

    def __init__(self, context, namespace='', **params):
        """``namespace``: the graph's (relative topics), apart from other tests' nodes."""
        params.setdefault('world', 'arm')
        super().__init__(context, 'arm_bridge_test', arm_io.PUBLISHED_TOPICS,
                         namespace=namespace or None, **params)
        self.muscle = self.publisher(topics.ARM_MUSCLE_COMMAND)
        self.guidance = self.publisher(topics.ARM_GUIDANCE)

    @property
    def joints(self):
        return self.got[topics.ARM_JOINT_STATES.name]

    @property
    def muscles(self):
        return self.got[topics.ARM_MUSCLE_STATES.name]

    def stamp(self):
        return stamp_to_ns(self.joints[-1].header.stamp)

    def answer(self, muscles=MuscleCommand(), guidance=HandGuidance(), stamp=None,
               topics_=('muscle', 'guidance')):
        stamp = self.stamp() if stamp is None else stamp
        if 'muscle' in topics_:
            self.muscle.publish(arm_io.muscle_command_message(muscles, stamp))
        if 'guidance' in topics_:
            self.guidance.publish(arm_io.guidance_message(guidance, stamp))

    def step(self, **kw):
        """Answer the current observation on both topics; wait for the next one."""
        n = len(self.joints)
        self.answer(**kw)
        sensors = (topics.ARM_MUSCLE_STATES, topics.ARM_STIMULUS, topics.ARM_HAND)
        self.spin_until(lambda: len(self.joints) > n and all(
            len(self.got[t.name]) >= len(self.joints) for t in sensors))
        return self.joints[-1], self.muscles[-1]


def _lockstep(context, namespace='', **extra):
    params = dict(mode='lockstep', wait_for_command_publishers=2, wait_for_subscribers=1,
                  lockstep_timeout=60.0)
    params.update(extra)
    h = Harness(context, namespace=namespace, **params)
    h.spin_until(lambda: len(h.joints) == 1 and len(h.muscles) == 1)
    return h


def test_lockstep_starts_only_once_every_sensor_stream_has_its_readers(context):
    # a second reader (a recorder) of the joint states alone must not start the run: the
    # muscle and stimulus streams it has not matched yet would lose their first steps
    with Harness(context, namespace='readers', mode='lockstep', wait_for_command_publishers=2,
                 wait_for_subscribers=2, lockstep_timeout=60.0) as h:
        reader = rclpy.create_node('second_reader', context=context, namespace='readers')
        h.executor.add_node(reader)
        try:
            recorded(reader, (topics.ARM_JOINT_STATES,))
            h.spin_for(1.5)
            assert len(h.joints) == 0
            recorded(reader, (topics.ARM_MUSCLE_STATES, topics.ARM_STIMULUS))
            h.spin_until(lambda: len(h.joints) == 1, timeout=10.0)
            assert h.stamp() == 0
        finally:
            h.executor.remove_node(reader)
            reader.destroy_node()


def test_lockstep_waits_for_every_publisher_of_every_command_topic(context):
    with _lockstep(context) as h:
        assert h.stamp() == 0
        h.answer(topics_=('muscle',))               # one of the two topics answered
        h.spin_for(0.5)
        assert len(h.joints) == 1
        h.answer(stamp=PERIOD_NS * 7, topics_=('guidance',))   # not this observation's stamp
        h.spin_for(0.5)
        assert len(h.joints) == 1
        h.answer(topics_=('guidance',))
        h.spin_until(lambda: len(h.joints) == 2)
        h.spin_for(0.3)
        assert len(h.joints) == 2 and h.stamp() == PERIOD_NS
        for k in range(2, 5):
            joints, _ = h.step()
            assert stamp_to_ns(joints.header.stamp) == k * PERIOD_NS
        assert h.bridge.timeouts == 0
        clocks = [stamp_to_ns(c.clock) for c in h.got[topics.CLOCK.name]]
        assert clocks == [k * PERIOD_NS for k in range(5)]


def test_a_second_commander_is_waited_for(context):
    h = _lockstep(context)
    other = rclpy.create_node('second_commander', context=h.bridge.context)
    pub = other.create_publisher(topics.ARM_MUSCLE_COMMAND.message_class(),
                                 topics.ARM_MUSCLE_COMMAND.name,
                                 topics.ARM_MUSCLE_COMMAND.qos_profile())
    h.executor.add_node(other)
    try:
        h.spin_until(lambda: h.bridge._cmd_subs[topics.ARM_MUSCLE_COMMAND.name]
                     .get_publisher_count() == 2)
        h.answer()
        h.spin_for(0.5)
        assert len(h.joints) == 1                    # the second muscle commander is missing
        pub.publish(arm_io.muscle_command_message(MuscleCommand(), h.stamp()))
        h.spin_until(lambda: len(h.joints) == 2)
    finally:
        h.close()
        other.destroy_node()


def test_messages_follow_the_conventions(context):
    with _lockstep(context) as h:
        joints, muscles = h.step()
        assert list(joints.name) == list(JOINT_NAMES)
        assert len(joints.position) == len(joints.velocity) == len(joints.effort) == 4
        assert 0.5 < joints.position[3] < 0.7                         # the elbow at rest, rad
        assert list(muscles.name) == list(MUSCLE_NAMES)
        assert all(f >= 0 for f in muscles.force) and 30 < muscles.force[BL] < 60
        assert list(muscles.control_mode) == [POSITION] * 11
        assert muscles.setpoint[BL] == pytest.approx(muscles.motor_position[BL], abs=1e-3)
        assert muscles.header.stamp == joints.header.stamp
        knob = h.got[topics.ARM_STIMULUS.name][-1]
        assert list(knob.name) == ['stimulus_knob'] and abs(knob.position[0]) < 0.02
        assert knob.header.stamp == joints.header.stamp
        hand = h.got[topics.ARM_HAND.name][-1]
        assert hand.header.frame_id == 'world' and hand.wrench.force.z == 0.0
        assert h.got[topics.WORLD_INFO.name]
        state = arm_io.observation_from_messages(joints, muscles, knob)
        assert state['joint_position'][3] == joints.position[3]


def test_commands_move_the_arm_and_bad_ones_are_survived(context):
    with _lockstep(context) as h:
        _, m0 = h.step()
        wind = m0.motor_position[BL] + 0.02
        for _ in range(40):
            joints, muscles = h.step(muscles=MuscleCommand(('biceps_longus',), (POSITION,),
                                                           (wind,)))
        assert muscles.setpoint[BL] == pytest.approx(wind)
        assert joints.position[3] > 0.8                             # the elbow flexed
        bad = MuscleCommand(('biceps_longus', 'no_such_unit', 'triceps', 'cuff_lateral'),
                            (POSITION, POSITION, FORCE, POSITION),
                            (math.nan, 0.01, 1e6, 9.0))
        _, muscles = h.step(muscles=bad)
        assert muscles.setpoint[BL] == pytest.approx(wind)          # NaN: the unit holds
        tri, lat = MUSCLE_NAMES.index('triceps'), MUSCLE_NAMES.index('cuff_lateral')
        assert muscles.control_mode[tri] == FORCE and muscles.setpoint[tri] == 250.0
        assert muscles.setpoint[lat] == 0.15
        msg = arm_io.muscle_command_message(MuscleCommand(('triceps',), (POSITION,), (0.0,)),
                                            h.stamp())
        msg.setpoint = [0.0, 1.0]                                   # arrays of unequal length
        n = len(h.joints)
        h.muscle.publish(msg)
        h.answer(topics_=('guidance',))
        h.spin_until(lambda: len(h.joints) > n)
        _, muscles = h.step(guidance=HandGuidance(True, (math.nan, 0.0, 1.0), 0.0))
        assert muscles.control_mode[tri] == FORCE      # the dropped message changed nothing
        assert h.got[topics.ARM_HAND.name][-1].wrench.force.z == 0.0   # NaN target: hand off
        _, muscles = h.step()
        assert not h.bridge.finished and h.bridge.timeouts == 0


def test_the_hand_lifts_the_arm_through_the_bridge(context):
    from sim_bridge.worlds.arm_model import REST_POSE, forward_kinematics
    q = list(REST_POSE)
    q[3] += 0.8
    target = tuple(forward_kinematics(q)[1])
    with _lockstep(context) as h:
        for _ in range(60):
            joints, _ = h.step(guidance=HandGuidance(True, target, 0.7))
        assert joints.position[3] > REST_POSE[3] + 0.4
        hand = h.got[topics.ARM_HAND.name][-1].wrench.force
        assert math.hypot(hand.x, hand.y, hand.z) > 3.0
        assert h.got[topics.ARM_STIMULUS.name][-1].position[0] == pytest.approx(0.7, abs=0.02)


def test_tf_places_the_forearm_at_the_world_joint_angles(context):
    """/tf of a step (its stamp) composed with /tf_static puts the forearm frame where the
    world's true joint angles put the elbow, pointing at the wrist pybullet reports; the
    joints' frames follow the angles on /arm/joint_states exactly (robot_state_publisher's
    rule), which differ from the true ones by the encoder noise only."""
    import numpy as np
    from tf_tree import frame_in
    from sim_bridge.worlds.arm_model import REST_POSE, forward_kinematics
    q = list(REST_POSE)
    q[1] += 0.5
    q[3] += 0.9
    target = tuple(forward_kinematics(q)[1])
    with _lockstep(context) as h:
        for _ in range(40):
            joints, _ = h.step(guidance=HandGuidance(True, target, 0.0))
        true_q, _ = h.bridge.world.joint_state()      # the world waits for the next answer
        wrist_true, _ = h.bridge.world.wrist()
        assert joints.position[3] > REST_POSE[3] + 0.5           # the elbow has moved
        h.spin_until(lambda: any(m.transforms[0].header.stamp == joints.header.stamp
                                 for m in h.got[topics.TF.name]))
        tf = next(m for m in reversed(h.got[topics.TF.name])
                  if m.transforms[0].header.stamp == joints.header.stamp)
        assert all(t.header.stamp == joints.header.stamp for t in tf.transforms)
        assert [t.child_frame_id for t in tf.transforms] == [
            'shoulder_abduction_link', 'shoulder_flexion_link', 'upper_arm', 'forearm']
        static = h.got[topics.TF_STATIC.name][-1].transforms
        tree = list(static) + list(tf.transforms)
        forearm = frame_in('world', 'forearm', tree)
        wrist = frame_in('world', 'wrist', tree)
        elbow_true, _ = forward_kinematics(true_q)
        assert np.linalg.norm(forearm[:3, 3] - elbow_true) < 2e-3          # m
        assert np.linalg.norm(wrist[:3, 3] - wrist_true) < 3e-3
        # the forearm's -z axis points from the elbow to the wrist
        direction = (wrist_true - elbow_true) / np.linalg.norm(wrist_true - elbow_true)
        assert float(-forearm[:3, 2] @ direction) > np.cos(5e-3)
        # exact against the published angles
        elbow_pub, wrist_pub = forward_kinematics(np.array(joints.position))
        np.testing.assert_allclose(forearm[:3, 3], elbow_pub, atol=1e-9)
        np.testing.assert_allclose(wrist[:3, 3], wrist_pub, atol=1e-9)
        rot = tf.transforms[3].transform.rotation                      # about -y by the elbow
        assert rot.x == rot.z == 0.0
        assert 2 * math.atan2(-rot.y, rot.w) == pytest.approx(joints.position[3], abs=1e-12)


def test_robot_description_parses_and_names_the_frames_on_tf(context):
    """/robot_description (latched) is a URDF whose links are exactly the frames on /tf and
    /tf_static but ``world``; each moving joint of it is on /tf, each fixed one on
    /tf_static."""
    import xml.etree.ElementTree as ElementTree
    from tf_tree import frame_ids
    with _lockstep(context) as h:
        h.step()
        h.spin_until(lambda: h.got[topics.ROBOT_DESCRIPTION.name] and h.got[topics.TF.name]
                     and h.got[topics.TF_STATIC.name])
        urdf = ElementTree.fromstring(h.got[topics.ROBOT_DESCRIPTION.name][-1].data)
        assert urdf.tag == 'robot' and urdf.get('name') == 'myorobotics_arm'
        links = {link.get('name') for link in urdf.iter('link')}
        moving = {(j.find('parent').get('link'), j.find('child').get('link'))
                  for j in urdf.iter('joint') if j.get('type') != 'fixed'}
        fixed = {(j.find('parent').get('link'), j.find('child').get('link'))
                 for j in urdf.iter('joint') if j.get('type') == 'fixed'}
        tf = h.got[topics.TF.name][-1]
        static = h.got[topics.TF_STATIC.name][-1]
        assert {(t.header.frame_id, t.child_frame_id) for t in tf.transforms} == moving
        assert fixed | {('world', 'mount')} == {(t.header.frame_id, t.child_frame_id)
                                                 for t in static.transforms}
        assert frame_ids([tf, static]) == links | {'world'}


def test_realtime_runs_at_the_control_period_and_lets_go_without_guidance(context):
    with Harness(context, mode='realtime', command_timeout=0.3) as h:
        h.spin_until(lambda: len(h.joints) >= 3)
        stamps = [stamp_to_ns(j.header.stamp) for j in h.joints[-3:]]
        assert all(b - a == PERIOD_NS for a, b in zip(stamps, stamps[1:]))
        from sim_bridge.worlds.arm_model import REST_POSE, forward_kinematics
        target = tuple(forward_kinematics(list(REST_POSE[:3]) + [1.2])[1])
        h.answer(guidance=HandGuidance(True, target, 0.0))
        h.spin_until(lambda: h.bridge._obs.hand_active, timeout=5.0)
        h.spin_until(lambda: not h.bridge._obs.hand_active, timeout=5.0)   # timed out
        assert h.joints[-1].position[3] > 0.6


def test_guide_answers_each_observation_exactly_once(context):
    from sim_bridge.arm_guide_node import ArmGuideNode
    guide = ArmGuideNode(context=context, parameter_overrides=[
        Parameter('use_sim_time', value=True), Parameter('scenario', value='sine_setpoint'),
        Parameter('teach_until', value=0.1), Parameter('duration', value=0.2),
        Parameter('exit_when_finished', value=True),
        Parameter('wait_for_command_subscribers', value=2)])
    h = Harness(context, mode='lockstep', max_steps=10, wait_for_command_publishers=2,
                wait_for_subscribers=1, lockstep_timeout=60.0)
    h.executor.add_node(guide)
    answers = recorded(h.node, (topics.ARM_GUIDANCE, topics.ARM_MUSCLE_COMMAND))
    h.node.destroy_publisher(h.muscle)          # only the guide commands here
    h.node.destroy_publisher(h.guidance)
    try:
        # one /diagnostics status of the guide (a second NodeDiagnostics once published a stale
        # one beside it)
        assert [pub.topic_name for pub in guide.publishers].count('/diagnostics') == 1
        h.spin_until(lambda: guide.done, timeout=30.0)
        h.spin_for(0.5)
        n = len(h.joints)
        assert n == 11 and h.bridge.timeouts == 0              # t = 0 .. 0.2 s
        for name, got in answers.items():
            stamps = [stamp_to_ns(m.header.stamp) for m in got]
            assert stamps == [k * PERIOD_NS for k in range(n)], name
        cmds = answers[topics.ARM_MUSCLE_COMMAND.name]
        assert len(cmds[0].name) == 11                         # every unit set at first
        assert all(list(c.name) == ['biceps_longus'] for c in cmds[1:5])   # then the sine
        assert all(len(c.name) == 0 for c in cmds[6:])         # after teach_until: nothing
        assert not any(g.hand_active for g in answers[topics.ARM_GUIDANCE.name])
        sp = [m.setpoint[BL] for m in h.muscles]
        assert sp[3] > sp[2] > sp[1] == pytest.approx(sp[0])     # the sine reached the arm
        guide.diagnostics.update()
        values = dict(guide.diagnostics.core.key_values())       # its /diagnostics status
        assert values['answers'] == str(n) and values['steps'] == str(n)
        assert int(values['inputs clock']) >= n and values['inputs world_info'] == '1'
        assert values['model scenario'] == 'sine_setpoint'
        assert values['model plan'].startswith('sine_setpoint, 0.20 s')
        assert values['phase'].startswith('end')
    finally:
        h.close()
        guide.destroy_node()


class GuideHarness(Spinning):
    """arm_guide on the lifts plan, fed the arm world's info and /clock by a test node that
    records its guidance (no bridge: the test is the clock)."""

    def __init__(self, context, namespace='', **params):
        import pybullet
        from sim_bridge.arm_guide_node import ArmGuideNode
        from sim_bridge.worlds.arm import ArmWorld
        from sensorimotor_common.world_info import to_message
        client = pybullet.connect(pybullet.DIRECT)
        try:
            description = ArmWorld(client, seed=0).describe()
        finally:
            pybullet.disconnect(client)
        params = dict({'scenario': 'lifts', 'seed': 1}, **params)
        self.guide = ArmGuideNode(context=context, parameter_overrides=[
            Parameter(k, value=v) for k, v in params.items()], namespace=namespace or None)
        self.peer = rclpy.create_node('guide_test_peer', context=context,
                                      namespace=namespace or None)
        self.answers = []
        self.peer.create_subscription(topics.ARM_GUIDANCE.message_class(),
                                      topics.ARM_GUIDANCE.name, self.answers.append,
                                      topics.ARM_GUIDANCE.qos_profile())
        self.info = self.peer.create_publisher(topics.WORLD_INFO.message_class(),
                                               topics.WORLD_INFO.name,
                                               topics.WORLD_INFO.qos_profile())
        self.clock = self.peer.create_publisher(topics.CLOCK.message_class(), topics.CLOCK.name,
                                                topics.CLOCK.qos_profile())
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.guide)
        self.executor.add_node(self.peer)
        self.good_info = to_message(description, {'trial_start_ns': 0})
        self.ns = 0
        self.spin_until(lambda: self.info.get_subscription_count()
                        and self.clock.get_subscription_count()
                        and self.guide._guidance_pub.get_subscription_count())
        self.info.publish(self.good_info)
        self.spin_until(lambda: self.guide.guide is not None)

    def tick(self):
        """The next good clock stamp (20 ms on): answered, with its stamp."""
        from rosgraph_msgs.msg import Clock
        from sensorimotor_common.conversions import ns_to_stamp
        self.ns += PERIOD_NS
        n = len(self.answers)
        self.clock.publish(Clock(clock=ns_to_stamp(self.ns)))
        self.spin_until(lambda: len(self.answers) > n)
        return self.answers[-1]

    def close(self):
        self.executor.shutdown()
        self.guide.destroy_node()
        self.peer.destroy_node()
