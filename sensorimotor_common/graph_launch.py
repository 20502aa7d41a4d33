"""Launch files from the process runner's graph descriptions, so the two cannot drift apart.

A graph is described once, as a list of
:class:`~sensorimotor_common.process_graph.NodeProcess`
(``applications.corridor_graph.processes``, ``applications.nav_htm_online.online_graph``,
``applications.docking_trials_dds.trial_graph``).  The package's
own runner starts those specs as processes; a launch file (for ROS installs with
``ros2 launch``) turns each into a ``launch_ros.actions.Node`` with :func:`node_arguments`: the
same executable, node name, namespace, parameter files, parameters, remappings and arguments.
A process of several nodes (``rename=False``, e.g. ``nav_htm_composed``) gets its
``node:param`` parameters as ``ros_arguments`` (``-p``), as the runner passes them.  A managed
node (``NodeProcess(managed=True)``: ``autostart:=false``) becomes a
``launch_ros.actions.LifecycleNode`` with the lifecycle events the runner's
``ProcessGraph.start`` stands for: ``configure`` as soon as it runs, ``activate`` when it
reaches ``inactive``.  :func:`launch_description` is a graph launch file's whole
``generate_launch_description``: its argument table (typed defaults, :func:`launch_values`)
and the function that builds the specs from the typed values.
No ROS import here: launch is imported only by :func:`launch_nodes` and
:func:`launch_description`.
"""
from __future__ import annotations

from sensorimotor_common.process_graph import _ros_value


def node_arguments(spec) -> dict:
    """The keyword arguments of ``launch_ros.actions.Node`` for one NodeProcess."""
    out = {'package': spec.package, 'executable': spec.executable, 'output': 'screen',
           'arguments': [str(a) for a in spec.arguments]}
    if spec.rename:
        out['name'] = spec.name
    remappings = [(str(a), str(b)) for a, b in spec.remappings.items()]
    if spec.namespace:
        ns = '/' + spec.namespace.strip('/')
        out['namespace'] = ns
        remappings.append(('/clock', f'{ns}/clock'))
    out['remappings'] = remappings
    parameters = [str(p) for p in spec.params_files]
    params = spec.parameters()
    if spec.rename:
        if params:
            parameters.append(params)
    else:
        out['ros_arguments'] = [a for k, v in params.items()
                                for a in ('-p', f'{k}:={_ros_value(v)}')]
    out['parameters'] = parameters
    return out


NAMESPACE_ARGUMENT = ('', 'namespace of the whole graph, e.g. /robot2')


def launch_values(arguments: dict, configurations: dict) -> dict:
    """The launch arguments' values, each of its default's type: ``arguments`` maps a name to
    (default, description), the default a str, int, float or bool; ``configurations`` the
    strings ``ros2 launch`` was given (``name:=value``; missing ones take the default).
    ``namespace`` is always there.  ValueError names an argument that does not parse."""
    out = {}
    for name, (default, _) in _declared(arguments).items():
        text = configurations.get(name)
        if text is None:
            out[name] = default
        elif isinstance(default, bool):
            if text.lower() not in ('true', 'false'):
                raise ValueError(f'launch argument {name}:={text!r}: expected true or false')
            out[name] = text.lower() == 'true'
        elif isinstance(default, (int, float)):
            try:
                out[name] = type(default)(text)
            except ValueError:
                raise ValueError(f'launch argument {name}:={text!r}: expected '
                                 f'{type(default).__name__}') from None
        else:
            out[name] = text
    return out


def launch_description(arguments: dict, graph):
    """A graph launch file's ``LaunchDescription``: one ``DeclareLaunchArgument`` per entry of
    ``arguments`` (name -> (default, description), see :func:`launch_values`) and
    ``namespace``, then the nodes of ``graph(values)`` (the NodeProcess specs for the typed
    values, :func:`launch_nodes`).  Needs ROS 2 launch."""
    from launch import LaunchDescription
    from launch.actions import DeclareLaunchArgument, OpaqueFunction

    def nodes(context):
        return launch_nodes(graph(launch_values(arguments, context.launch_configurations)))
    return LaunchDescription(
        [DeclareLaunchArgument(k, default_value=_launch_text(v), description=d)
         for k, (v, d) in _declared(arguments).items()] + [OpaqueFunction(function=nodes)])


def _declared(arguments: dict) -> dict:
    """A launch file's arguments and ``namespace``, which every graph launch file takes."""
    return {**arguments, 'namespace': NAMESPACE_ARGUMENT}


def _launch_text(value) -> str:
    """A default as ``ros2 launch`` shows and parses it."""
    return str(value).lower() if isinstance(value, bool) else str(value)


def launch_nodes(specs) -> list:
    """``launch_ros.actions.Node`` actions for the specs, and for a managed spec a
    ``LifecycleNode`` with its configure and activate events (needs ROS 2 launch)."""
    from launch_ros.actions import Node
    out = []
    for spec in specs:
        if spec.managed:
            out += lifecycle_actions(spec)
        else:
            out.append(Node(**node_arguments(spec)))
    return out


def lifecycle_actions(spec) -> list:
    """A managed spec as launch actions: the handler that activates the node once it is
    inactive, the ``LifecycleNode``, and the event that configures it."""
    from launch.actions import EmitEvent, RegisterEventHandler
    from launch.events import matches_action
    from launch_ros.actions import LifecycleNode
    from launch_ros.event_handlers import OnStateTransition
    from launch_ros.events.lifecycle import ChangeState
    from lifecycle_msgs.msg import Transition
    kw = node_arguments(spec)
    kw.setdefault('namespace', '')
    node = LifecycleNode(**kw)

    def change(transition_id):
        return EmitEvent(event=ChangeState(lifecycle_node_matcher=matches_action(node),
                                           transition_id=transition_id))
    activate = RegisterEventHandler(OnStateTransition(
        target_lifecycle_node=node, start_state='configuring', goal_state='inactive',
        entities=[change(Transition.TRANSITION_ACTIVATE)]))
    return [activate, node, change(Transition.TRANSITION_CONFIGURE)]
