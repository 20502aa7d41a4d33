"""ROS parameters of every node: one :class:`ParamSpec` per parameter, declared once.

A node keeps its parameters as a tuple of specs beside its code, registers that table with
:func:`register` under its node name and the name of its YAML in ``config/``, and declares it
with :func:`declare` (an rclpy declaration with a ``ParameterDescriptor``: description, range,
read-only).  ``test/unit/test_params_yaml.py`` imports every executable, so every registered
table, and checks each ``config/*.yaml`` against its table with :func:`yaml_problems`; a YAML
without a registered table fails there.  Only :func:`descriptor` and :func:`declare` touch ROS
(rcl_interfaces is imported inside them), so node packages and tests can read tables without it.

What :func:`declare` guarantees every node: a parameter name the node does not declare (a
misspelt ``-p imge_width:=320``, or one in a ``--params-file`` section for the node) is refused
at start with the list of the names it knows; a value outside its range or choices, or one its
spec's ``validate`` rejects, is refused at start, and later
``set_parameters`` calls with such a value are refused too; and every node also declares the
:data:`COMMON_PARAMETERS` (``stamp_tolerance``, read by
:class:`sensorimotor_common.inputs.StampGuard`).
"""
from __future__ import annotations

from contextlib import contextmanager
from dataclasses import dataclass
from typing import Callable

# parameters rclpy declares on every node, with their types
BUILTIN_PARAMETERS = {'use_sim_time': bool, 'start_type_description_service': bool}
# parameter-name prefixes rclpy itself reads (QoS overrides of publishers and subscriptions)
BUILTIN_PREFIXES = ('qos_overrides.',)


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
    validate: Callable[[object], object] | None = None

    def check(self, value) -> None:
        """Raise ValueError if ``value`` is outside the choices or the range, or if
        ``validate(value)`` raises ValueError (its message names the problem)."""
        if self.validate is not None:
            try:
                self.validate(value)
            except (ValueError, TypeError) as exc:
                raise ValueError(f'parameter {self.name!r}: {exc}') from None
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
    constraints = 'one of: ' + ', '.join(spec.choices) if spec.choices else ''
    desc = ParameterDescriptor(description=spec.description, read_only=spec.read_only,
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


# declared by :func:`declare` on every node (unless its table has the name)
COMMON_PARAMETERS = (
    ParamSpec('stamp_tolerance', 10.0, 'input stamps more than this many seconds ahead of the '
              "node's clock (on sim time: also behind it) are rejected with a throttled "
              'warning and never adopted; 0 = no check', 0.0, 1e9),
)

# node names sharing this process (a composed process): a parameter name known to any of
# them is not "unknown" to the others (an unprefixed -p goes to every node of the process)
_PROCESS_NODES: tuple = ()


@contextmanager
def shared_process(node_names):
    """Within the block, :func:`declare` accepts the parameter names of every node in
    ``node_names`` (registered tables) on each of them (``nav_htm_composed``)."""
    global _PROCESS_NODES
    saved, _PROCESS_NODES = _PROCESS_NODES, tuple(node_names)
    try:
        yield
    finally:
        _PROCESS_NODES = saved


def _given_names(node) -> list:
    """Names of the parameter overrides rclpy collected for ``node`` (``-p``, params files,
    ``parameter_overrides``)."""
    overrides = getattr(node, '_parameter_overrides', None) or {}
    return sorted(overrides)


def declare(node, specs, overrides: dict | None = None) -> dict:
    """Declare every spec (and :data:`COMMON_PARAMETERS`) on ``node``; return ``{name:
    value}`` of the values in force.

    ``overrides`` maps parameter names to command-line values (None = "not given"); a given
    one wins over the declared value (``--params-file`` or default) and is converted to the
    spec's type.  rclpy rejects a wrong type or an out-of-range declared value itself; choices,
    ``validate`` and the range of the value in force are checked here, and a parameter name
    given to the node but declared by none of its specs is refused (ValueError naming the
    parameter and listing the known ones).  Later ``set_parameters`` calls are checked by the
    same specs.
    """
    specs = tuple(specs)
    own = {s.name for s in specs}
    specs = specs + tuple(s for s in COMMON_PARAMETERS if s.name not in own)
    known = {s.name for s in specs} | set(BUILTIN_PARAMETERS)
    for other in _PROCESS_NODES:
        known |= {s.name for s in NODE_TABLES.get(other, ((), ''))[0]}
    unknown = [name for name in _given_names(node)
               if name not in known and not name.startswith(BUILTIN_PREFIXES)]
    if unknown:
        names = ', '.join(sorted({s.name for s in specs}))
        raise ValueError(f'unknown parameter{"s" if len(unknown) > 1 else ""} '
                         f'{", ".join(unknown)} for node {node.get_name()} (misspelt?); its '
                         f'parameters are: {names}')
    overrides = overrides or {}
    values = {}
    for spec in specs:
        value = node.declare_parameter(spec.name, spec.default, descriptor(spec)).value
        given = overrides.get(spec.name)
        if given is not None:
            value = type(spec.default)(given)
        spec.check(value)
        values[spec.name] = value
    by_name = {s.name: s for s in specs}

    def on_set(params):
        from rcl_interfaces.msg import SetParametersResult
        for param in params:
            spec = by_name.get(param.name)
            if spec is None:
                continue
            try:
                spec.check(param.value)
            except (ValueError, TypeError) as exc:
                return SetParametersResult(successful=False, reason=str(exc))
        return SetParametersResult(successful=True)

    node.add_on_set_parameters_callback(on_set)
    return values


# node name -> (its table, the file name of its YAML in config/)
NODE_TABLES: dict[str, tuple[tuple[ParamSpec, ...], str]] = {}


def register(node_name: str, table, yaml_name: str) -> tuple[ParamSpec, ...]:
    """Record that node ``node_name`` declares ``table`` and is configured by
    ``config/<yaml_name>``; return the table (as a tuple).

    Call it at module level beside the table.  ValueError if the node name is already
    registered with another table or YAML, or if the table repeats a parameter name.
    """
    table = tuple(table)
    names = [spec.name for spec in table]
    if len(set(names)) != len(names):
        raise ValueError(f'table of {node_name!r} repeats a parameter name: {names}')
    entry = (table, yaml_name)
    if NODE_TABLES.setdefault(node_name, entry) != entry:
        raise ValueError(f'node {node_name!r} is already registered with '
                         f'{NODE_TABLES[node_name][1]!r}')
    return table


def _type_name(value) -> str:
    # bool before int: True is an int in Python but a different ROS parameter type
    for kind in (bool, int, float, str):
        if isinstance(value, kind):
            return kind.__name__
    return type(value).__name__


def yaml_problems(node_name: str, table, data) -> list[str]:
    """Everything that would make ``--params-file`` reject or silently ignore a YAML.

    ``data`` is the parsed YAML (``yaml.safe_load``); the result is empty when it is exactly
    ``{node_name: {ros__parameters: {...}}}`` holding every parameter of ``table`` with the
    declared type, within its range and choices, and nothing undeclared (but the rclpy
    built-ins of :data:`BUILTIN_PARAMETERS` and the optional :data:`COMMON_PARAMETERS`).
    """
    if not isinstance(data, dict) or set(data) != {node_name}:
        return [f'top level must be exactly {{{node_name}: ...}}, got '
                f'{list(data) if isinstance(data, dict) else data!r}']
    body = data[node_name]
    if not isinstance(body, dict) or set(body) != {'ros__parameters'}:
        return [f'{node_name} must hold exactly ros__parameters']
    params = body['ros__parameters']
    if not isinstance(params, dict):
        return [f'{node_name}.ros__parameters must be a mapping, got {params!r}']
    problems = []
    specs = {s.name: s for s in table}
    common = {s.name: s for s in COMMON_PARAMETERS if s.name not in specs}
    for key, value in params.items():
        if key in BUILTIN_PARAMETERS:
            if _type_name(value) != BUILTIN_PARAMETERS[key].__name__:
                problems.append(f'{key}: expected {BUILTIN_PARAMETERS[key].__name__}, '
                                f'got {value!r}')
            continue
        spec = specs.get(key) or common.get(key)
        if spec is None:
            problems.append(f'{key}: not declared by {node_name}')
            continue
        if _type_name(value) != _type_name(spec.default):
            problems.append(f'{key}: declared {_type_name(spec.default)}, YAML has '
                            f'{_type_name(value)} {value!r}')
            continue
        try:
            spec.check(value)
        except ValueError as exc:
            problems.append(str(exc))
    missing = sorted(set(specs) - set(params))
    if missing:
        problems.append(f'declared but missing from the YAML: {", ".join(missing)}')
    return problems
