"""arm_io: arm observations to messages and command messages to the pending arm command."""
import math

import numpy as np
import pybullet as pb
import pytest

pytest.importorskip('rclpy')
pytest.importorskip('sensorimotor_interfaces.msg')

from sensorimotor_common import topics  # noqa: E402
from sensorimotor_common.conversions import stamp_to_ns  # noqa: E402
from sim_bridge import arm_io  # noqa: E402
from sim_bridge.worlds.arm import ArmWorld  # noqa: E402
from sim_bridge.worlds.arm_model import (FORCE, HOLD, JOINT_NAMES, MUSCLE_NAMES,  # noqa: E402
                                         POSITION, ArmCommand, HandGuidance, MuscleCommand)


@pytest.fixture(scope='module')
def obs():
    cid = pb.connect(pb.DIRECT)
    try:
        world = ArmWorld(cid, seed=4)
        world.step(ArmCommand(guidance=HandGuidance(True, (0.25, -0.05, 0.95), 0.3)))
        return world.step()
    finally:
        pb.disconnect(cid)


def test_observation_messages_carry_every_reading_at_one_stamp(obs):
    out = arm_io.observation_messages(obs)
    assert [t for t, _ in out] == [topics.CLOCK, topics.ARM_JOINT_STATES,
                                   topics.ARM_MUSCLE_STATES, topics.ARM_STIMULUS,
                                   topics.ARM_HAND]
    msgs = {t.name: m for t, m in out}
    stamp = stamp_to_ns(msgs[topics.CLOCK.name].clock)
    assert stamp == 40_000_000
    for t, m in out[1:]:
        assert stamp_to_ns(m.header.stamp) == stamp, t.name
        assert isinstance(m, t.message_class())
    js = msgs[topics.ARM_JOINT_STATES.name]
    assert list(js.name) == list(JOINT_NAMES)
    assert list(js.position) == obs.joint_position.tolist()
    assert list(js.velocity) == obs.joint_velocity.tolist()
    assert list(js.effort) == obs.joint_torque.tolist()
    ms = msgs[topics.ARM_MUSCLE_STATES.name]
    assert list(ms.name) == list(MUSCLE_NAMES)
    for field in ('motor_position', 'motor_velocity', 'spring_elongation', 'force', 'setpoint'):
        assert list(getattr(ms, field)) == getattr(obs, field).tolist(), field
    assert list(ms.control_mode) == [POSITION] * 11
    knob = msgs[topics.ARM_STIMULUS.name]
    assert list(knob.name) == ['stimulus_knob'] and knob.position[0] == obs.knob_angle
    hand = msgs[topics.ARM_HAND.name]
    assert hand.header.frame_id == 'world'
    f = hand.wrench.force
    assert [f.x, f.y, f.z] == obs.hand_force.tolist() and abs(f.z) > 0.0


def test_recorded_messages_back_to_arrays(obs):
    msgs = {t.name: m for t, m in arm_io.observation_messages(obs)}
    state = arm_io.observation_from_messages(msgs[topics.ARM_JOINT_STATES.name],
                                             msgs[topics.ARM_MUSCLE_STATES.name],
                                             msgs[topics.ARM_STIMULUS.name])
    assert state['time'] == pytest.approx(obs.time)
    assert np.array_equal(state['joint_position'], obs.joint_position)
    assert np.array_equal(state['force'], obs.force)
    assert state['knob_angle'] == obs.knob_angle


def test_command_messages_round_trip_and_merge_later_wins():
    cmd = MuscleCommand(('biceps_longus', 'triceps'), (POSITION, FORCE), (0.031, 40.0))
    msg = arm_io.muscle_command_message(cmd, 123_000_000)
    assert stamp_to_ns(msg.header.stamp) == 123_000_000 == arm_io.stamp_ns_of(msg)
    back, problems = arm_io.muscle_command_from_message(msg)
    assert back == cmd and problems == []
    g = HandGuidance(True, (0.2, -0.1, 0.9), 0.8)
    gmsg = arm_io.guidance_message(g, 5)
    assert arm_io.guidance_from_message(gmsg) == g and gmsg.header.frame_id == 'world'
    pending, _ = arm_io.merge(HOLD, topics.ARM_MUSCLE_COMMAND.name, msg)
    later = arm_io.muscle_command_message(
        MuscleCommand(('biceps_longus',), (POSITION,), (0.02,)), 5)
    pending, _ = arm_io.merge(pending, topics.ARM_MUSCLE_COMMAND.name, later)
    pending, _ = arm_io.merge(pending, topics.ARM_GUIDANCE.name, gmsg)
    setpoints = dict(zip(pending.muscles.names, pending.muscles.setpoints))
    assert setpoints == {'triceps': 40.0, 'biceps_longus': 0.02} and pending.guidance == g
    assert arm_io.consumed(pending) == HOLD
    assert not arm_io.is_zero(pending) and arm_io.is_zero(arm_io.zero_command())
    with pytest.raises(ValueError):
        arm_io.merge(HOLD, '/cmd_vel', msg)


def test_bad_command_messages():
    msg = arm_io.muscle_command_message(MuscleCommand(('triceps',), (POSITION,), (0.0,)), 0)
    msg.setpoint = [0.0, 1.0]
    cmd, problems = arm_io.muscle_command_from_message(msg)
    assert cmd is None and '1 names, 1 modes and 2 setpoints' in problems[0]
    pending, problems = arm_io.merge(HOLD, topics.ARM_MUSCLE_COMMAND.name, msg)
    assert pending == HOLD and problems
    # values pass through unchanged: the world clamps and reports (test_arm_world)
    nan = arm_io.muscle_command_message(MuscleCommand(('x',), (POSITION,), (math.nan,)), 0)
    cmd, _ = arm_io.muscle_command_from_message(nan)
    assert cmd.names == ('x',) and math.isnan(cmd.setpoints[0])
    text = arm_io.describe_command(ArmCommand(cmd, HandGuidance()))
    assert 'x POSITION nan' in text and 'hand off' in text
