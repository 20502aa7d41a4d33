"""Parameter tables for the sim-bridge nodes: one :class:`ParamSpec` per parameter, declared once.

Each node keeps a tuple of specs; :func:`declare` turns them into rclpy declarations with a
``ParameterDescriptor`` (description, range, read-only) and returns the values.  The same table
drives the YAML check in ``test/unit/test_params_yaml.py``.  Only ``declare`` imports rclpy.
"""
from __future__ import annotations

from dataclasses import dataclass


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
