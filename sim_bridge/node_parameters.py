"""Parameter tables of the sim-bridge nodes (:class:`~sensorimotor_common.parameters.ParamSpec`).

Each node has a tuple of specs here, registered under its node name and YAML in ``config/``;
the nodes declare them with :func:`sensorimotor_common.parameters.declare`, and the same tables
drive the YAML check in ``test/unit/test_params_yaml.py``.
"""
from __future__ import annotations

from sensorimotor_common.parameters import ParamSpec, register
from sim_bridge.worlds import WORLDS


# --- sim_bridge (sim_bridge/sim_bridge_node.py) ------------------------------------------------
MODES = ('realtime', 'lockstep')

BRIDGE_PARAMETERS = (
    ParamSpec('world', 'corridor', 'name of the world to load: ' + ', '.join(sorted(WORLDS))),
    ParamSpec('mode', 'realtime', 'realtime: wall-clock pacing; lockstep: one control period '
              'per received command', choices=MODES),
    ParamSpec('seed', 0, 'seed of the world (start pose, sensor noise)', 0, 2**31 - 1),
    ParamSpec('gui', False, 'open the pybullet GUI (needs a display); false = headless DIRECT'),
    ParamSpec('image_width', 160, 'camera image width, px', 8, 640),
    ParamSpec('image_height', 120, 'camera image height, px', 8, 480),
    ParamSpec('camera_rate', 10.0, 'realtime: camera frames per second, Hz', 0.1, 60.0),
    ParamSpec('odom_rate', 30.0, 'realtime: physics ticks and odometry/imu/clock messages '
              'per second, Hz', 1.0, 240.0),
    ParamSpec('control_period', 0.0, 'lockstep: sim seconds per step; 0 = the world default',
              0.0, 10.0),
    ParamSpec('command_timeout', 1.5, 'realtime: keep the last command at most this long, '
              's, then stop the robot', 0.01, 60.0, read_only=False),
    ParamSpec('lockstep_timeout', 5.0, 'lockstep: wall seconds to wait for the command of a '
              'step before keeping the last one', 0.01, 600.0, read_only=False),
    ParamSpec('max_steps', 0, 'stop after this many steps (lockstep) or ticks (realtime); '
              '0 = unlimited', 0, 10**9),
    ParamSpec('duration', 0.0, 'stop after this much sim time, s; 0 = unlimited', 0.0, 1e7),
    ParamSpec('wait_for_command_publishers', 1, 'lockstep: publish the first observation only '
              'once this many command publishers are matched', 0, 100),
    ParamSpec('wait_for_subscribers', 0, 'lockstep: and once each stream the world names has '
              'this many matched subscribers (the ground-truth pose; the arm\'s joint, muscle '
              'and stimulus states)', 0, 100),
    ParamSpec('discovery_timeout', 30.0, 'lockstep: wall seconds to wait for those matches '
              'before starting anyway', 0.0, 600.0),
    # docking world only (sim_bridge/docking_io.py WORLD_PARAMETERS; other worlds ignore them)
    ParamSpec('latency', 'none', 'docking: sensorimotor cycle latency of paper Table 1 (lan '
              '366.0 +- 84.5 ms, wifi 797.7 +- 187.1 ms) or none',
              choices=('none', 'lan', 'wifi')),   # = sim_bridge.latency.LATENCY_NAMES
    ParamSpec('camera_share', 0.5, 'docking: fraction of each cycle latency that delays the '
              'camera frames', 0.0, 1.0),
    ParamSpec('command_share', -1.0, 'docking: fraction of each cycle latency that delays the '
              'walk commands; negative = 1 - camera_share', -1.0, 1.0),
    # corridor world only (sim_bridge/corridor_io.py world_arguments)
    ParamSpec('start_jitter', 0.03, 'corridor: std of the start position per axis, m (each '
              'draw cut at 3 std); 0.10 = the varied starts of the online rate', 0.0, 0.2),
    ParamSpec('start_yaw_jitter', 2.0, 'corridor: std of the start heading, deg (cut at 3 '
              'std); 5 = the varied starts of the online rate', 0.0, 10.0),
    ParamSpec('layout_jitter', 0.0, 'corridor: the doors, the chair and the cabinet up to this '
              'far from their nominal places, m, drawn per seed; 0 = the nominal layout',
              0.0, 0.3),
    ParamSpec('chair_turn', 20.0, 'corridor: with layout_jitter the chair is turned by up to '
              'this much, deg', 0.0, 90.0),
    # arm world only (sim_bridge/arm_io.py world_arguments)
    ParamSpec('arm_noise', 1.0, "arm: scale of the sensor noise and quantisation (1 = the real "
              "arm's, 0 = exact readings)", 0.0, 10.0),
)
register('sim_bridge', BRIDGE_PARAMETERS, 'sim_bridge.yaml')


# --- corridor_demonstrator (sim_bridge/corridor_demonstrator_node.py) -----------------------
DEMONSTRATOR_PARAMETERS = (
    ParamSpec('seed', 0, 'seed of the demonstration variations (speed noise)', 0, 2**31 - 1),
    ParamSpec('sample_period', 1.0, 'sim seconds between commands (the paper samples at 1 Hz); '
              'in lockstep keep it <= the bridge control period', 0.01, 60.0),
    ParamSpec('exit_when_finished', False, 'exit once the route is finished and the stop '
              'command was answered by a new observation; false = keep sending zeros'),
    ParamSpec('wait_for_command_subscribers', 0, 'send the first command only once /cmd_vel '
              'has this many matched subscriptions (e.g. bridge + recorder = 2), so a recorder '
              'that matched late loses no command; 0 = do not wait', 0, 64),
    ParamSpec('operator', 'perception', 'perception: drive by the RGB-D frames (ROI depth and '
              'landmark bearing, CorridorOperator); pose: follow the route on the true pose '
              '(CorridorDemonstrator)', choices=('perception', 'pose')),
)
register('corridor_demonstrator', DEMONSTRATOR_PARAMETERS, 'corridor_demonstrator.yaml')


# --- arm_guide (sim_bridge/arm_guide_node.py) ----------------------------------------------
ARM_SCENARIOS = ('handshake', 'lifts', 'stimulus_lifts', 'sine_setpoint')  # = arm_guidance's

ARM_GUIDE_PARAMETERS = (
    ParamSpec('scenario', 'handshake', 'what the person and the experimenter do: handshake '
              '(ellipse, POSITION mode), lifts (random pauses 0-5 s, FORCE mode), '
              'stimulus_lifts (a knob turn before each lift, then the test phase), '
              'sine_setpoint (biceps_longus sine, no hand)', choices=ARM_SCENARIOS),
    ParamSpec('seed', 0, 'seed of every variation of the person (sizes, periods, pauses, '
              'amplitudes, stimuli)', 0, 2**31 - 1),
    ParamSpec('teach_until', -1.0, 'stimulus_lifts: start of the test phase; sine_setpoint: '
              'the biceps is commanded until then; s of sim time, negative = the scenario\'s '
              '(120 s, 100 s)', -1.0, 1e6),
    ParamSpec('stimulus_strength', 1.0, 'strength of the teaching stimuli (1 = a full 1.2 rad '
              'knob turn, < 1 weaker)', 0.0, 2.0),
    ParamSpec('test_strengths', [1.0, 0.5, 1.0], 'stimulus_lifts: strengths of the test '
              "phase's knob turns, in order (the hand off the arm)"),
    ParamSpec('duration', 0.0, 'end of the plan, s of sim time; 0 = the scenario\'s (120 s, '
              '150 s for lifts, the end of the test phase for stimulus_lifts)', 0.0, 1e6),
    ParamSpec('exit_when_finished', False, 'exit after answering the first observation at or '
              'after the end; false = keep answering (hand off, setpoints held)'),
    ParamSpec('wait_for_command_subscribers', 0, 'send the first answer only once '
              '/sim/arm/guidance has this many matched subscriptions (e.g. bridge + recorder '
              '= 2), so a late recorder loses nothing; 0 = do not wait', 0, 64),
)
register('arm_guide', ARM_GUIDE_PARAMETERS, 'arm_guide.yaml')
