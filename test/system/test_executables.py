"""Every declared executable is where ``ros2 run`` looks; the launch file matches the graph.

``ros2 run PKG EXE`` resolves ``get_package_prefix(PKG)/lib/PKG/EXE``; the same lookup here.
Skips when the package is not installed/sourced (``colcon test`` sets AMENT_PREFIX_PATH).
"""
import ast
import importlib.util
import os
from pathlib import Path

import pytest

from sim_bridge.corridor_graph import NODES, PACKAGE, RECORDED_TOPICS

pytestmark = pytest.mark.system
ROOT = Path(__file__).resolve().parents[2]
LAUNCH_FILE = ROOT / 'launch' / 'corridor_demo.launch.py'


def _console_scripts():
    """name -> 'module:function' from setup.py's CONSOLE_SCRIPTS list (parsed, not run)."""
    tree = ast.parse((ROOT / 'setup.py').read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Assign) and any(
                isinstance(t, ast.Name) and t.id == 'CONSOLE_SCRIPTS' for t in node.targets):
            entries = ast.literal_eval(node.value)
            return dict((part.strip() for part in e.split('=', 1)) for e in entries)
    raise AssertionError('setup.py has no CONSOLE_SCRIPTS list')


@pytest.fixture(scope='module')
def prefix():
    try:
        from ament_index_python.packages import get_package_prefix
        return get_package_prefix(PACKAGE)
    except (ImportError, LookupError, OSError, ValueError) as exc:
        pytest.skip(f'{PACKAGE} is not installed where ament_index can see it: {exc}')


def test_every_console_script_is_where_ros2_run_looks(prefix):
    scripts = _console_scripts()
    assert {'sim_bridge', 'corridor_demonstrator', 'corridor_demo'} <= set(scripts)
    missing = []
    for exe in scripts:
        path = os.path.join(prefix, 'lib', PACKAGE, exe)
        if not (os.path.isfile(path) and os.access(path, os.X_OK)):
            missing.append(path)
    assert not missing, f'not installed (rebuild with colcon?): {missing}'


def test_console_scripts_point_at_functions_that_exist():
    for exe, target in _console_scripts().items():
        module, func = target.split(':')
        spec = importlib.util.find_spec(module)
        assert spec is not None, f'{exe}: no module {module}'
        tree = ast.parse(Path(spec.origin).read_text())
        names = {n.name for n in tree.body if isinstance(n, ast.FunctionDef)}
        assert func in names, f'{exe}: {module} has no function {func}'


def test_configs_and_launch_file_are_installed(prefix):
    share = Path(prefix) / 'share' / PACKAGE
    assert (share / 'launch' / LAUNCH_FILE.name).is_file()
    for entry in NODES:
        if entry['config']:
            assert (share / 'config' / entry['config']).is_file()


def _launch_nodes(tree):
    """(executable, name) of every ``Node(...)`` call in the launch file, in order."""
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Call) and getattr(node.func, 'id', None) == 'Node':
            kw = {k.arg: k.value for k in node.keywords}
            found.append((ast.literal_eval(kw['executable']), ast.literal_eval(kw['name']),
                          kw['package']))
    found.sort(key=lambda item: (item[2].lineno, item[2].col_offset))
    return found


def test_launch_file_parses_and_matches_the_graph_description():
    source = LAUNCH_FILE.read_text()
    tree = ast.parse(source, filename=str(LAUNCH_FILE))
    compile(tree, str(LAUNCH_FILE), 'exec')
    functions = [n.name for n in tree.body if isinstance(n, ast.FunctionDef)]
    assert 'generate_launch_description' in functions
    nodes = _launch_nodes(tree)
    assert [(e, n) for e, n, _ in nodes] == [(e['executable'], e['name']) for e in NODES]
    for _, _, package in nodes:
        assert isinstance(package, ast.Name) and package.id == 'PACKAGE'
    # every node the graph starts is a declared executable
    assert {e['executable'] for e in NODES} <= set(_console_scripts())
    assert 'cmd_vel' in RECORDED_TOPICS and '/clock' in RECORDED_TOPICS


def test_launch_file_loads_with_ros2_launch_when_installed(prefix):
    launch = pytest.importorskip('launch')
    if not hasattr(launch, 'LaunchDescription'):  # only the repo's launch/ folder, no ROS launch
        pytest.skip('ROS 2 launch is not installed')
    pytest.importorskip('launch_ros')
    spec = importlib.util.spec_from_file_location('corridor_demo_launch', LAUNCH_FILE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    description = module.generate_launch_description()
    from launch_ros.actions import Node
    nodes = [a for a in description.entities if isinstance(a, Node)]
    assert [n.node_executable for n in nodes] == [e['executable'] for e in NODES]
