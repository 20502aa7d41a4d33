"""Parameter tables for the sim-bridge nodes: one :class:`ParamSpec` per parameter, declared once.

Each node has a tuple of specs here; :func:`declare` turns them into rclpy declarations with a
``ParameterDescriptor`` (description, range, read-only) and returns the values.  The same tables
drive the YAML check in ``test/unit/test_params_yaml.py``.  Only the functions import rclpy.
"""
from __future__ import annotations

from dataclasses import dataclass

from sim_bridge.worlds import WORLDS


@dataclass(frozen=True)
class ParamSpec:
    """One node parameter: name, default (its type is the declared type), description, limits.

    ``minimum``/``maximum`` become an IntegerRange or FloatingPointRange; ``choices`` lists the
    accepted strings; ``read_only`` marks parameters that cannot change while the node runs.
    """

    name: str
    default: object
    description: str
    minimum: float | None = None
    maximum: float | None = None
    choices: tuple[str, ...] = ()
    read_only: bool = True

    def check(self, value) -> None:
        """Raise ValueError if ``value`` is outside the choices or the range."""
        if self.choices and value not in self.choices:
            raise ValueError(f'parameter {self.name!r} must be one of '
                             f'{", ".join(map(repr, self.choices))}, got {value!r}')
        if self.minimum is not None and value < self.minimum:
            raise ValueError(f'parameter {self.name!r} must be >= {self.minimum}, got {value!r}')
        if self.maximum is not None and value > self.maximum:
            raise ValueError(f'parameter {self.name!r} must be <= {self.maximum}, got {value!r}')


def descriptor(spec: ParamSpec):
    """The rcl_interfaces ParameterDescriptor of a spec."""
    from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
    text = spec.description
    constraints = ''
    if spec.choices:
        constraints = 'one of: ' + ', '.join(spec.choices)
    desc = ParameterDescriptor(description=text, read_only=spec.read_only,
                               additional_constraints=constraints)
    if spec.minimum is not None or spec.maximum is not None:
        if isinstance(spec.default, bool):
            raise ValueError(f'bool parameter {spec.name!r} cannot have a range')
        if isinstance(spec.default, int):
            desc.integer_range = [IntegerRange(
                from_value=int(spec.minimum if spec.minimum is not None else -2**63),
                to_value=int(spec.maximum if spec.maximum is not None else 2**63 - 1), step=1)]
        else:
            desc.floating_point_range = [FloatingPointRange(
                from_value=float(spec.minimum if spec.minimum is not None else -1e308),
                to_value=float(spec.maximum if spec.maximum is not None else 1e308), step=0.0)]
    return desc


def declare(node, specs) -> dict:
    """Declare every spec on ``node``; return ``{name: value}``.

    rclpy rejects a wrong type or an out-of-range value itself; choices are checked here
    (ValueError naming the parameter).
    """
    values = {}
    for spec in specs:
        value = node.declare_parameter(spec.name, spec.default, descriptor(spec)).value
        spec.check(value)
        values[spec.name] = value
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
)


# --- corridor_demonstrator (sim_bridge/corridor_demonstrator_node.py) -----------------------
DEMONSTRATOR_PARAMETERS = (
    ParamSpec('seed', 0, 'seed of the demonstration variations (speed noise)', 0, 2**31 - 1),
    ParamSpec('sample_period', 1.0, 'sim seconds between commands (the paper samples at 1 Hz); '
              'in lockstep keep it <= the bridge control period', 0.01, 60.0),
    ParamSpec('exit_when_finished', False, 'exit once the route is finished and the stop '
              'command was answered by a new observation; false = keep sending zeros'),
)


# node name -> (its table, its YAML in config/)
NODE_TABLES = {
    'sim_bridge': (BRIDGE_PARAMETERS, 'sim_bridge.yaml'),
    'corridor_demonstrator': (DEMONSTRATOR_PARAMETERS, 'corridor_demonstrator.yaml'),
}
