"""ROS parameters of every node: one :class:`ParamSpec` per parameter, declared once.

A node keeps its parameters as a tuple of specs beside its code, registers that table with
:func:`register` under its node name and the name of its YAML in ``config/``, and declares it
with :func:`declare` (an rclpy declaration with a ``ParameterDescriptor``: description, range,
read-only).  ``test/unit/test_params_yaml.py`` imports every executable, so every registered
table, and checks each ``config/*.yaml`` against its table with :func:`yaml_problems`; a YAML
without a registered table fails there.  Only :func:`descriptor` and :func:`declare` touch ROS
(rcl_interfaces is imported inside them), so node packages and tests can read tables without it.
"""
from __future__ import annotations

from dataclasses import dataclass

# parameters rclpy declares on every node, with their types
BUILTIN_PARAMETERS = {'use_sim_time': bool}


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


def declare(node, specs, overrides: dict | None = None) -> dict:
    """Declare every spec on ``node``; return ``{name: value}`` of the values in force.

    ``overrides`` maps parameter names to command-line values (None = "not given"); a given
    one wins over the declared value (``--params-file`` or default) and is converted to the
    spec's type.  rclpy rejects a wrong type or an out-of-range declared value itself; choices
    and the range of the value in force are checked here (ValueError naming the parameter).
    """
    overrides = overrides or {}
    values = {}
    for spec in specs:
        value = node.declare_parameter(spec.name, spec.default, descriptor(spec)).value
        given = overrides.get(spec.name)
        if given is not None:
            value = type(spec.default)(given)
        spec.check(value)
        values[spec.name] = value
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
    built-ins of :data:`BUILTIN_PARAMETERS`).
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
    for key, value in params.items():
        if key in BUILTIN_PARAMETERS:
            if _type_name(value) != BUILTIN_PARAMETERS[key].__name__:
                problems.append(f'{key}: expected {BUILTIN_PARAMETERS[key].__name__}, '
                                f'got {value!r}')
            continue
        spec = specs.get(key)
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
