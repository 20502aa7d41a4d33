"""Launch files from the process runner's graph descriptions, so the two cannot drift apart.

A graph is described once, as a list of
:class:`~sensorimotor_common.process_graph.NodeProcess` (``sim_bridge.corridor_graph.processes``,
``nav_htm.online.online_graph``, ``docking_predictor.trials_dds.trial_graph``).  The package's
own runner starts those specs as processes; a launch file (for ROS installs with
``ros2 launch``) turns each into a ``launch_ros.actions.Node`` with :func:`node_arguments`: the
same executable, node name, namespace, parameter files, parameters, remappings and arguments.
A process of several nodes (``rename=False``, e.g. ``nav_htm_composed``) gets its
``node:param`` parameters as ``ros_arguments`` (``-p``), as the runner passes them.  No ROS
import here: launch is imported only by :func:`launch_nodes`.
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
    if spec.rename:
        if spec.params:
            parameters.append(dict(spec.params))
    else:
        out['ros_arguments'] = [a for k, v in spec.params.items()
                                for a in ('-p', f'{k}:={_ros_value(v)}')]
    out['parameters'] = parameters
    return out


def launch_nodes(specs) -> list:
    """``launch_ros.actions.Node`` actions for the specs (needs ROS 2 launch)."""
    from launch_ros.actions import Node
    return [Node(**node_arguments(s)) for s in specs]
