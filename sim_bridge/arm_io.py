"""Myorobotics arm world <-> ROS messages: the only place where arm data meets message types.

``observation_messages`` turns one :class:`~sim_bridge.worlds.arm.ArmObservation` into the
(topic, message) pairs the bridge publishes, clock first:

* ``/arm/joint_states`` (sensor_msgs/JointState): the four joints in ``JOINT_NAMES`` order,
  position rad, velocity rad/s, effort = the tendons' torque N m;
* ``/tf`` (tf2_msgs/TFMessage): the frames of the four moving joints at those positions, as
  robot_state_publisher computes them from the URDF (``mount -> shoulder_abduction_link ->
  shoulder_flexion_link -> upper_arm -> forearm``);
* ``/arm/muscle_states`` (sensorimotor_interfaces/MuscleStates): the 11 units;
* ``/arm/stimulus`` (sensor_msgs/JointState): ``['stimulus_knob']``, position rad;
* ``/sim/arm/hand`` (geometry_msgs/WrenchStamped, frame ``world``): the hand's force on the
  wrist (ground truth);

and every message of a step carries the step's stamp.  Latched once at the start
(:func:`static_messages`): ``/robot_description`` (the arm's URDF) and ``/tf_static``
(``world -> mount``, the arm stands at the world's origin; ``forearm -> wrist``, the point
the hand holds).  Commands come on two topics, each
stamped with the observation it answers: ``/arm/muscle_command``
(sensorimotor_interfaces/MuscleCommand -> :class:`MuscleCommand`) and ``/sim/arm/guidance``
(sensorimotor_interfaces/ArmGuidance -> :class:`HandGuidance`).  :func:`merge` folds each
received message into the command pending for the next step (muscle setpoints merge, the last
one for a unit wins; the last guidance wins); the world clamps what is out of range and ignores
unknown units, unknown modes and non-finite setpoints, and :func:`adjustments` hands its report
to the bridge, which warns (throttled).  The guide node builds its messages with
:func:`muscle_command_message` and :func:`guidance_message`, so both sides share one mapping.

Lockstep (``STAMPED_COMMANDS``): the bridge steps once every matched publisher of each command
topic has answered the current observation's stamp, or after ``lockstep_timeout``.
"""
from __future__ import annotations

from dataclasses import dataclass
import math

from sensorimotor_common import topics
from sensorimotor_common.conversions import ns_to_stamp
from sim_bridge.corridor_io import time_to_ns, world_info  # noqa: F401 (re-export)
from sim_bridge.worlds.arm_model import (HOLD, JOINT_NAMES, MODE_NAMES, RELEASED, ArmCommand,
                                         HandGuidance, MuscleCommand)

# The arm graph's topics, in publish order (the clock goes first): the sensors, then the
# frames and the robot description.
SENSOR_TOPICS = (topics.CLOCK, topics.ARM_JOINT_STATES, topics.ARM_MUSCLE_STATES,
                 topics.ARM_STIMULUS, topics.ARM_HAND, topics.WORLD_INFO)
FRAME_TOPICS = (topics.TF, topics.TF_STATIC, topics.ROBOT_DESCRIPTION)
PUBLISHED_TOPICS = SENSOR_TOPICS + FRAME_TOPICS
COMMAND_TOPICS = (topics.ARM_MUSCLE_COMMAND, topics.ARM_GUIDANCE)
COMMAND_TOPIC = topics.ARM_MUSCLE_COMMAND
# what wait_for_subscribers counts: each stamped sensor stream (a reader of the arm, such as
# arm_htm or a recorder, reads all three)
WAITED_TOPICS = (topics.ARM_JOINT_STATES, topics.ARM_MUSCLE_STATES, topics.ARM_STIMULUS)
WORLD_INFO_TOPIC = topics.WORLD_INFO
STAMPED_COMMANDS = True
KNOB_NAME = 'stimulus_knob'
URDF_FILE = 'myorobotics_arm.urdf'            # sim_bridge/models; the world names it too
MAX_UNITS = 64                  # units a MuscleCommand may name (the arm has 11)


@dataclass(frozen=True)
class Frames:
    """Frame ids stamped on the arm messages (JointState carries none, as drivers do)."""

    world: str = 'world'
    joints: str = ''
    mount: str = 'mount'                      # the URDF's root link, at the world's origin


def world_arguments(params: dict) -> dict:
    """Bridge parameters -> ArmWorld keyword arguments (the sensor noise scale)."""
    return {'noise': float(params.get('arm_noise', 1.0))}


def message_arguments(description: dict) -> tuple:
    """Extra arguments of :func:`observation_messages` for a world description: the frames
    and the arm's URDF file (``sim_bridge/models``)."""
    return (Frames(), description['body']['urdf'])


def static_messages(description: dict, frames: Frames = Frames()) -> list:
    """/tf_static and /robot_description of the arm: the URDF's fixed joint (``forearm ->
    wrist``) and ``world -> mount`` (the world loads the arm at its origin)."""
    from sim_bridge.robot_description import static_messages as build
    return build(description['body']['urdf'], [(frames.world, frames.mount, (0.0, 0.0, 0.0),
                                                 (0.0, 0.0, 0.0, 1.0))])


def realtime_rate(params: dict, world) -> float:
    """Realtime ticks per second: the arm runs at its control rate (50 Hz) in both modes."""
    return 1.0 / float(world.control_period)


# --- commands -------------------------------------------------------------------------------

def muscle_command_from_message(msg) -> tuple[MuscleCommand | None, list[str]]:
    """sensorimotor_interfaces/MuscleCommand -> (MuscleCommand or None, problems).

    None when the three arrays differ in length or name more than :data:`MAX_UNITS` units
    (the message is dropped).  Values are passed
    on as given (the world clamps and reports); a mode outside uint8 cannot arrive.
    """
    if max(len(msg.name), len(msg.control_mode), len(msg.setpoint)) > MAX_UNITS:
        return None, [f'{topics.ARM_MUSCLE_COMMAND.name} dropped: more than {MAX_UNITS} units']
    names, modes, values = list(msg.name), list(msg.control_mode), list(msg.setpoint)
    if not (len(names) == len(modes) == len(values)):
        return None, [f'{topics.ARM_MUSCLE_COMMAND.name} dropped: {len(names)} names, '
                      f'{len(modes)} modes and {len(values)} setpoints']
    return MuscleCommand(tuple(str(n) for n in names), tuple(int(m) for m in modes),
                         tuple(float(v) for v in values)), []


def guidance_from_message(msg) -> HandGuidance:
    """sensorimotor_interfaces/ArmGuidance -> HandGuidance (checked by the world)."""
    p = msg.hand_target
    return HandGuidance(bool(msg.hand_active), (float(p.x), float(p.y), float(p.z)),
                        float(msg.knob_command))


def merge(pending: ArmCommand, topic_name: str, msg) -> tuple[ArmCommand, list[str]]:
    """Fold a command message received on ``topic_name`` into the pending command."""
    if topic_name == topics.ARM_GUIDANCE.name:
        return ArmCommand(pending.muscles, guidance_from_message(msg)), []
    if topic_name == topics.ARM_MUSCLE_COMMAND.name:
        cmd, problems = muscle_command_from_message(msg)
        if cmd is None:
            return pending, problems
        return ArmCommand(pending.muscles.merged(cmd), pending.guidance), problems
    raise ValueError(f'{topic_name} is not an arm command topic')


def stamp_ns_of(msg) -> int:
    """The header stamp of a command message in ns (the observation it answers)."""
    s = msg.header.stamp
    return int(s.sec) * 1_000_000_000 + int(s.nanosec)


def zero_command() -> ArmCommand:
    """Nothing commanded and the hand off the arm (start, reset, realtime timeout)."""
    return ArmCommand(guidance=RELEASED)


def consumed(command: ArmCommand) -> ArmCommand:
    """What stays pending after a step applied ``command``: nothing (the world keeps the
    setpoints and the guidance in force)."""
    return HOLD


def is_zero(command: ArmCommand) -> bool:
    """True when the command does not keep a hand on the arm."""
    return command.guidance is None or not command.guidance.active


def adjustments(requested: ArmCommand, obs) -> tuple[str, ...]:
    """What the world changed in the command (clamped setpoints, ignored units, ...)."""
    return tuple(obs.adjusted)


def was_clamped(requested, applied, tol: float = 1e-9) -> bool:
    """Not used for the arm (see :func:`adjustments`): the world reports its changes itself."""
    return False


def describe_command(command: ArmCommand) -> str:
    """'(3 units: biceps_longus POSITION 0.031, ...; hand on (0.20, -0.05, 0.95), knob 0.00)'."""
    parts = [f'{n} {MODE_NAMES.get(m, m)} {v:.4g}' for n, m, v in zip(
        command.muscles.names, command.muscles.modes, command.muscles.setpoints)]
    text = f'({len(parts)} units' + (': ' + ', '.join(parts[:3]) if parts else '')
    text += ', ...' if len(parts) > 3 else ''
    g = command.guidance
    if g is not None:
        text += ('; hand on ({:.2f}, {:.2f}, {:.2f})'.format(*g.target) if g.active
                 else '; hand off') + f', knob {g.knob:.2f}'
    return text + ')'


def muscle_command_message(cmd: MuscleCommand, stamp_ns: int):
    """MuscleCommand -> sensorimotor_interfaces/MuscleCommand stamped ``stamp_ns``."""
    msg = topics.ARM_MUSCLE_COMMAND.message_class()()
    msg.header.stamp = ns_to_stamp(int(stamp_ns))
    msg.name = [str(n) for n in cmd.names]
    msg.control_mode = [int(m) for m in cmd.modes]
    msg.setpoint = [float(v) for v in cmd.setpoints]
    return msg


def guidance_message(g: HandGuidance, stamp_ns: int, frames: Frames = Frames()):
    """HandGuidance -> sensorimotor_interfaces/ArmGuidance stamped ``stamp_ns``."""
    msg = topics.ARM_GUIDANCE.message_class()()
    msg.header.stamp = ns_to_stamp(int(stamp_ns))
    msg.header.frame_id = frames.world
    msg.hand_active = bool(g.active)
    p = msg.hand_target
    p.x, p.y, p.z = (float(v) for v in g.target)
    msg.knob_command = float(g.knob)
    return msg


# --- observations ---------------------------------------------------------------------------

def _floats(values) -> list[float]:
    return [float(v) for v in values]


def joint_states(obs, stamp, frames: Frames = Frames()):
    """The absolute joint encoders -> sensor_msgs/JointState."""
    from sensor_msgs.msg import JointState
    msg = JointState()
    msg.header.stamp = stamp
    msg.header.frame_id = frames.joints
    msg.name = list(obs.joint_names)
    msg.position = _floats(obs.joint_position)
    msg.velocity = _floats(obs.joint_velocity)
    msg.effort = _floats(obs.joint_torque)
    return msg


def muscle_states(obs, stamp):
    """The 11 units' proprioception -> sensorimotor_interfaces/MuscleStates."""
    msg = topics.ARM_MUSCLE_STATES.message_class()()
    msg.header.stamp = stamp
    msg.name = list(obs.muscle_names)
    msg.motor_position = _floats(obs.motor_position)
    msg.motor_velocity = _floats(obs.motor_velocity)
    msg.spring_elongation = _floats(obs.spring_elongation)
    msg.force = _floats(obs.force)
    msg.setpoint = _floats(obs.setpoint)
    msg.control_mode = [int(m) for m in obs.control_mode]
    return msg


def stimulus(obs, stamp, frames: Frames = Frames()):
    """The knob -> sensor_msgs/JointState ``['stimulus_knob']``, position rad."""
    from sensor_msgs.msg import JointState
    msg = JointState()
    msg.header.stamp = stamp
    msg.header.frame_id = frames.joints
    msg.name = [KNOB_NAME]
    msg.position = [float(obs.knob_angle)]
    return msg


def hand_wrench(obs, stamp, frames: Frames = Frames()):
    """The hand's force on the wrist -> geometry_msgs/WrenchStamped in the world frame."""
    from geometry_msgs.msg import WrenchStamped
    msg = WrenchStamped()
    msg.header.stamp = stamp
    msg.header.frame_id = frames.world
    f = msg.wrench.force
    f.x, f.y, f.z = _floats(obs.hand_force)
    return msg


def joint_frames(joints, urdf_file: str = URDF_FILE):
    """/tf of the moving joints at the positions of a sensor_msgs/JointState (its stamp)."""
    from sim_bridge.robot_description import (joint_transforms, tf_message, transform,
                                              urdf_text)
    return tf_message(transform(p, c, xyz, q, joints.header.stamp) for p, c, xyz, q in
                      joint_transforms(urdf_text(urdf_file), joints.name, joints.position))


def observation_messages(obs, frames: Frames = Frames(), urdf_file: str = URDF_FILE):
    """One observation -> list of (Topic, message): clock, joints, their frames, muscles,
    knob, hand."""
    from rosgraph_msgs.msg import Clock
    stamp = ns_to_stamp(time_to_ns(obs.time))
    joints = joint_states(obs, stamp, frames)
    return [(topics.CLOCK, Clock(clock=stamp)),
            (topics.ARM_JOINT_STATES, joints),
            (topics.TF, joint_frames(joints, urdf_file)),
            (topics.ARM_MUSCLE_STATES, muscle_states(obs, stamp)),
            (topics.ARM_STIMULUS, stimulus(obs, stamp, frames)),
            (topics.ARM_HAND, hand_wrench(obs, stamp, frames))]


def observation_from_messages(joints, muscles, knob) -> dict:
    """The recorded messages of one step -> arrays (for readers of the bags): ``time`` s,
    ``joint_position`` / ``joint_velocity`` / ``joint_torque`` (4,) in JOINT_NAMES order,
    ``motor_position`` ... ``control_mode`` (11,) in the message's unit order, ``knob_angle``."""
    import numpy as np
    order = [list(joints.name).index(n) for n in JOINT_NAMES]
    s = joints.header.stamp
    return {
        'time': s.sec + s.nanosec * 1e-9,
        'joint_position': np.asarray(joints.position, float)[order],
        'joint_velocity': np.asarray(joints.velocity, float)[order],
        'joint_torque': np.asarray(joints.effort, float)[order],
        'muscle_names': tuple(muscles.name),
        **{k: np.asarray(getattr(muscles, k), float) for k in (
            'motor_position', 'motor_velocity', 'spring_elongation', 'force', 'setpoint')},
        'control_mode': np.asarray(list(muscles.control_mode), int),
        'knob_angle': float(knob.position[0]) if len(knob.position) else math.nan,
    }
