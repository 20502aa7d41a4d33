"""The algorithm cores import nothing of ROS (parsed with ast, not by importing)."""
import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
ROS_MODULES = {'rclpy', 'std_msgs', 'sensor_msgs', 'geometry_msgs', 'nav_msgs', 'rosgraph_msgs',
               'builtin_interfaces', 'std_srvs', 'rcl_interfaces', 'ament_index_python'}


def _imports(path):
    tree = ast.parse(path.read_text(), filename=str(path))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield alias.name.split('.')[0], node.lineno
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            yield node.module.split('.')[0], node.lineno


def test_htm_core_imports_no_ros():
    offenders = [f'{p.relative_to(ROOT)}:{line} imports {mod}'
                 for p in sorted((ROOT / 'htm_core').rglob('*.py'))
                 for mod, line in _imports(p) if mod in ROS_MODULES]
    assert not offenders, '\n'.join(offenders)


def test_worlds_import_no_ros():
    offenders = [f'{p.relative_to(ROOT)}:{line} imports {mod}'
                 for p in sorted((ROOT / 'sim_bridge' / 'worlds').rglob('*.py'))
                 for mod, line in _imports(p) if mod in ROS_MODULES]
    assert not offenders, '\n'.join(offenders)


def test_no_node_package_imports_another():
    systems = {'nav_htm', 'docking_predictor', 'arm_conditioning'}
    offenders = []
    for system in systems:
        for p in sorted((ROOT / system).rglob('*.py')):
            for mod, line in _imports(p):
                if mod in systems - {system}:
                    offenders.append(f'{p.relative_to(ROOT)}:{line} imports {mod}')
    assert not offenders, '\n'.join(offenders)
