"""Every declared executable is where ``ros2 run`` looks; the launch file matches the graph.

``ros2 run PKG EXE`` resolves ``get_package_prefix(PKG)/lib/PKG/EXE``; the same lookup here.
Skips when the package is not installed/sourced (``colcon test`` sets AMENT_PREFIX_PATH).
"""
import ast
import importlib.util
import os
from pathlib import Path

import pytest

from optional_tools import skip_without

from applications.corridor_graph import NODES, PACKAGE, RECORDED_TOPICS

pytestmark = pytest.mark.system
ROOT = Path(__file__).resolve().parents[2]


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
    for launch_file in LAUNCH_GRAPHS:
        assert (share / 'launch' / launch_file).is_file()
    for entry in NODES:
        if entry['config']:
            assert (share / 'config' / entry['config']).is_file()


# launch file -> (graph module, graph function, ``ros2 launch`` arguments, the same graph in
# the function's own terms)
LAUNCH_GRAPHS = {
    'corridor_demo.launch.py': ('applications.corridor_graph', 'processes',
                                {'output': 'b', 'seed': '3', 'mode': 'realtime'},
                                dict(bag='b', seed=3, realtime=True)),
    'nav_htm_online.launch.py': ('applications.nav_htm_online', 'online_graph',
                                 {'model': 'm', 'seed': '2', 'bag': 'b', 'impulse_step': '65',
                                  'composed': 'True'},
                                 dict(model='m', seed=2, bag='b', impulse_step=65,
                                      composed=True)),
    'docking_trials.launch.py': ('applications.docking_trials_dds', 'trial_graph',
                                 {'model': 'm', 'latency': 'lan', 'learning': 'true'},
                                 dict(model_dir='m', latency='lan', learning=True)),
    'arm_htm.launch.py': ('applications.arm_htm_graph', 'htm_graph',
                          {'output': 'b', 'scenario': 'lifts', 'duration': '3.0',
                           'fields_file': 'f.yaml'},
                          dict(bag='b', scenario='lifts', seed=2, duration=3.0,
                               htm={'fields_file': 'f.yaml', 'learn': True,
                                    'recall_from': -1.0})),
}


def _launch_module(launch_file):
    """The launch file as a module (it imports no ROS 2 launch at module level)."""
    path = ROOT / 'launch' / launch_file
    spec = importlib.util.spec_from_file_location(path.stem.replace('.', '_'), path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _launched_argv(kw: dict) -> list:
    """The command line ``ros2 launch`` gives a launch_ros Node with these arguments (its
    parameters as ``-p``; launch writes dicts to a temporary file, the same values)."""
    from sensorimotor_common.process_graph import _ros_value
    ros = ['-r', f'__node:={kw["name"]}'] if 'name' in kw else []
    if 'namespace' in kw:
        ros += ['-r', f'__ns:={kw["namespace"]}']
    for p in kw['parameters']:
        if isinstance(p, str):
            ros += ['--params-file', p]
        else:
            ros += [a for k, v in p.items() for a in ('-p', f'{k}:={_ros_value(v)}')]
    ros += list(kw.get('ros_arguments', []))
    for a, b in kw['remappings']:
        ros += ['-r', f'{a}:={b}']
    return [kw['executable'], *kw['arguments'], '--ros-args', *ros]


def _runner_argv(spec) -> list:
    argv = spec.command(executable=spec.executable)
    head, ros = argv[:argv.index('--ros-args') + 1], argv[argv.index('--ros-args') + 1:]
    return head + ros


def _as_sets(argv):
    """argv with the ``--ros-args`` part as a set of (flag, value) pairs (order-free)."""
    k = argv.index('--ros-args')
    pairs = {(argv[i], argv[i + 1]) for i in range(k + 1, len(argv) - 1, 2)}
    return argv[:k], pairs


@pytest.mark.parametrize('launch_file', sorted(LAUNCH_GRAPHS))
@pytest.mark.parametrize('namespace', ['', '/robot2'])
def test_launch_files_launch_the_runners_graphs(launch_file, namespace):
    """Each launch file builds its nodes, from its typed arguments, with the graph function
    the runner uses: the same specs as the function called in its own terms, and a launch
    Node of each names the same executable, node name, namespace, parameter files,
    parameters, remappings and arguments as the runner's command line."""
    import importlib
    from sensorimotor_common.graph_launch import launch_values, node_arguments
    module, function, launch_args, kwargs = LAUNCH_GRAPHS[launch_file]
    tree = ast.parse((ROOT / 'launch' / launch_file).read_text())
    imported = {(n.module, a.name) for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)
                for a in n.names}
    assert {(module, function), ('sensorimotor_common.graph_launch', 'launch_description')} \
        <= imported
    launch = _launch_module(launch_file)
    values = launch_values(launch.ARGUMENTS, {**launch_args, 'namespace': namespace})
    launched = launch.graph(values)
    specs = getattr(importlib.import_module(module), function)(**kwargs, namespace=namespace)
    def commands(graph):
        return [_as_sets(_runner_argv(s)) for s in graph]
    assert commands(launched) == commands(specs)
    assert specs and {s.executable for s in specs} <= set(_console_scripts())
    for spec in specs:
        kw = node_arguments(spec)
        assert kw['package'] == PACKAGE
        assert _as_sets(_launched_argv(kw)) == _as_sets(_runner_argv(spec)), spec.name
        if spec.managed:          # a LifecycleNode the launch file configures and activates
            assert kw['parameters'][-1]['autostart'] is False and 'name' in kw
        if namespace:
            assert kw['namespace'] == namespace
            assert ('/clock', f'{namespace}/clock') in kw['remappings']


def test_launch_arguments_are_typed_by_their_defaults():
    from sensorimotor_common.graph_launch import launch_values
    table = {'seed': (2, ''), 'duration': (60.0, ''), 'learn': (True, ''), 'output': ('b', '')}
    assert launch_values(table, {}) == {'seed': 2, 'duration': 60.0, 'learn': True,
                                        'output': 'b', 'namespace': ''}
    got = launch_values(table, {'seed': '7', 'duration': '1.5', 'learn': 'False',
                                'output': '3', 'namespace': '/r2'})
    assert got == {'seed': 7, 'duration': 1.5, 'learn': False, 'output': '3', 'namespace': '/r2'}
    for bad in ({'seed': '2.5'}, {'learn': 'yes'}, {'duration': 'long'}):
        with pytest.raises(ValueError, match=next(iter(bad))):
            launch_values(table, bad)
    with pytest.raises(ValueError, match='mode'):
        _launch_module('corridor_demo.launch.py').graph(launch_values(
            _launch_module('corridor_demo.launch.py').ARGUMENTS, {'mode': 'fast'}))


@pytest.mark.parametrize('module, function', [
    ('applications/corridor_demo.py', 'processes'),
    ('applications/nav_htm_online.py', 'online_graph'),
    ('applications/docking_trials_dds.py', 'trial_graph'),
    ('applications/arm_experiments.py', 'htm_graph')])
def test_runners_start_the_described_graphs(module, function):
    """Each runner builds its graph with the function its launch file uses."""
    tree = ast.parse((ROOT / module).read_text())
    called = {getattr(n.func, 'id', getattr(n.func, 'attr', None)) for n in ast.walk(tree)
              if isinstance(n, ast.Call)}
    assert function in called, f'{module} does not call {function}'


def test_corridor_graph_description():
    assert [s.name for s in __import__('applications.corridor_graph', fromlist=['x']).processes(
        'b')] == [e['name'] for e in NODES]
    assert {e['executable'] for e in NODES} <= set(_console_scripts())
    assert 'cmd_vel' in RECORDED_TOPICS and '/clock' in RECORDED_TOPICS


@pytest.mark.parametrize('launch_file', sorted(LAUNCH_GRAPHS))
def test_launch_file_loads_with_ros2_launch_when_installed(prefix, launch_file):
    try:
        import launch
        import launch_ros  # noqa: F401
    except ImportError as exc:
        skip_without('ROS 2 launch', str(exc))
    if not hasattr(launch, 'LaunchDescription'):  # only the repo's launch/ folder, no ROS launch
        skip_without('ROS 2 launch', 'launch is not ROS 2 launch')
    description = _launch_module(launch_file).generate_launch_description()
    assert description.entities
