"""The corridor demonstration graph for ROS installs with ``ros2 launch``.

    ros2 launch sensorimotor_prediction corridor_demo.launch.py seed:=0 output:=corridor_bag

Starts the recorder, the demonstrator and the sim bridge, the very specs ``corridor_demo``
runs as processes (``applications.corridor_graph.processes``, turned into launch Nodes by
``sensorimotor_common.graph_launch``; ``test/system/test_executables.py`` checks they agree).
``namespace:=/robot2`` moves the whole graph (and its /clock).  The demonstrator exits at the
end of the route; stop the rest with Ctrl-C.
"""
from applications.corridor_graph import processes
from sensorimotor_common.graph_launch import launch_description

# name -> (default, description); the default's type is the argument's (and namespace:=)
ARGUMENTS = {
    'seed': (0, 'seed of the world and the demonstration'),
    'mode': ('lockstep', 'lockstep | realtime'),
    'gui': (False, 'pybullet GUI'),
    'output': ('corridor_bag', 'bag directory to create'),
}


def graph(a: dict) -> list:
    """The graph's NodeProcess specs for the typed launch arguments ``a``."""
    if a['mode'] not in ('lockstep', 'realtime'):
        raise ValueError(f"mode:={a['mode']!r}: expected lockstep or realtime")
    return processes(a['output'], seed=a['seed'], realtime=a['mode'] == 'realtime',
                     gui=a['gui'], namespace=a['namespace'])


def generate_launch_description():
    return launch_description(ARGUMENTS, graph)
