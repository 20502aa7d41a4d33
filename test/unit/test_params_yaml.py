"""Each config/*.yaml of the sim-bridge nodes matches the parameter table the node declares.

The tables in ``sim_bridge/node_parameters.py`` are what the nodes pass to ``declare_parameter``
(see test/node/test_bridge_node.py for the same YAML going through rclpy's --params-file).
"""
from pathlib import Path

import pytest
import yaml

from sim_bridge.node_parameters import BRIDGE_PARAMETERS, NODE_TABLES, ParamSpec

ROOT = Path(__file__).resolve().parents[2]
# parameters rclpy declares on every node
BUILTIN = {'use_sim_time': bool}


def _type_name(value) -> str:
    # bool before int: True is an int in Python but a different ROS parameter type
    for kind in (bool, int, float, str):
        if isinstance(value, kind):
            return kind.__name__
    return type(value).__name__


def yaml_problems(node_name: str, table, data) -> list[str]:
    """Everything that would make ``--params-file`` reject or silently ignore this YAML."""
    problems = []
    if not isinstance(data, dict) or set(data) != {node_name}:
        return [f'top level must be exactly {{{node_name}: ...}}, got '
                f'{list(data) if isinstance(data, dict) else data!r}']
    body = data[node_name]
    if not isinstance(body, dict) or set(body) != {'ros__parameters'}:
        return [f'{node_name} must hold exactly ros__parameters']
    params = body['ros__parameters']
    specs = {s.name: s for s in table}
    for key, value in params.items():
        if key in BUILTIN:
            if _type_name(value) != BUILTIN[key].__name__:
                problems.append(f'{key}: expected {BUILTIN[key].__name__}, got {value!r}')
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


@pytest.mark.parametrize('node_name', sorted(NODE_TABLES))
def test_yaml_matches_declarations(node_name):
    table, filename = NODE_TABLES[node_name]
    data = yaml.safe_load((ROOT / 'config' / filename).read_text())
    assert yaml_problems(node_name, table, data) == []


@pytest.mark.parametrize('node_name', sorted(NODE_TABLES))
def test_yaml_holds_the_declared_defaults(node_name):
    table, filename = NODE_TABLES[node_name]
    params = yaml.safe_load((ROOT / 'config' / filename).read_text())[node_name]['ros__parameters']
    differ = {s.name: (params[s.name], s.default) for s in table if params[s.name] != s.default}
    assert differ == {}


def test_checker_catches_type_range_choice_and_unknown_key():
    good = {'sim_bridge': {'ros__parameters': {s.name: s.default for s in BRIDGE_PARAMETERS}}}
    assert yaml_problems('sim_bridge', BRIDGE_PARAMETERS, good) == []
    cases = {'camera_rate': 10, 'image_width': 4, 'mode': 'fast', 'gui': 1, 'worlds': 'x'}
    for key, value in cases.items():
        bad = {'sim_bridge': {'ros__parameters': dict(good['sim_bridge']['ros__parameters'])}}
        bad['sim_bridge']['ros__parameters'][key] = value
        assert yaml_problems('sim_bridge', BRIDGE_PARAMETERS, bad), key
    assert yaml_problems('bridge', BRIDGE_PARAMETERS, good)


def test_specs_have_descriptions_and_consistent_limits():
    for table, _ in NODE_TABLES.values():
        for spec in table:
            assert isinstance(spec, ParamSpec) and spec.description
            spec.check(spec.default)  # a default outside its own range would be a typo
            if spec.minimum is not None and spec.maximum is not None:
                assert spec.minimum <= spec.maximum
