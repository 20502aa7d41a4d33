"""Parameter tables of the sim-bridge nodes (:class:`~sensorimotor_common.parameters.ParamSpec`).

Each node has a tuple of specs here, registered under its node name and YAML in ``config/``;
the nodes declare them with :func:`sensorimotor_common.parameters.declare`, and the same tables
drive the YAML check in ``test/unit/test_params_yaml.py``.
"""
from __future__ import annotations

import math

from sensorimotor_common.parameters import ParamSpec, register
from sim_bridge.worlds import WORLDS


def parse_start_pose(text: str):
    """'x, y, yaw' (m, m, rad; brackets and spaces allowed) -> (x, y, yaw); '' -> None.

    ValueError unless it is three finite numbers.
    """
    body = str(text).strip().strip('[]()').replace(',', ' ').split()
    if not body:
        return None
    try:
        values = tuple(float(v) for v in body)
    except ValueError:
        raise ValueError(f"start_pose must be 'x, y, yaw', got {text!r}") from None
    if len(values) != 3 or not all(math.isfinite(v) for v in values):
        raise ValueError(f"start_pose must be three finite numbers 'x, y, yaw', got {text!r}")
    return values


# --- sim_bridge (sim_bridge/bridge_node.py) ------------------------------------------------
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
    ParamSpec('wait_for_subscribers', 0, 'lockstep: and once the ground-truth pose topic has '
              'this many matched subscribers', 0, 100),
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
    # /sim/reset (the next trial in the same graph), read at each reset
    ParamSpec('trial_seed', -1, 'seed of the world at the next /sim/reset; negative = seed + '
              'the number of resets so far', -1, 2**31 - 1, read_only=False),
    ParamSpec('start_pose', '', "start pose 'x, y, yaw' (m, m, rad) at the next /sim/reset, "
              'for worlds that take one (docking); empty = the random start', read_only=False,
              validate=parse_start_pose),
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
)
register('corridor_demonstrator', DEMONSTRATOR_PARAMETERS, 'corridor_demonstrator.yaml')
