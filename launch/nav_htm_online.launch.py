"""The Nav-HTM closed loop (the Nav-HTM paper's online experiment) for ROS installs with ``ros2
launch``.

    ros2 launch sensorimotor_prediction nav_htm_online.launch.py model:=models/nav seed:=1

The encoder and the Nav-HTM node (or ``composed:=true``: both in one process), the lockstep
corridor bridge, and with ``bag:=DIR`` the recorder: the very specs ``nav_htm_online`` runs
(``applications.nav_htm_online.online_graph``, turned into launch Nodes by
``sensorimotor_common.graph_launch``).  ``namespace:=/robot2`` moves the whole graph.
"""
from applications.nav_htm_online import online_graph
from sensorimotor_common.graph_launch import launch_description

# name -> (default, description); the default's type is the argument's (and namespace:=)
ARGUMENTS = {
    'model': ('', 'model folder written by nav_htm_train (required)'),
    'seed': (1, 'seed of the corridor world'),
    'max_steps': (200, 'bridge steps before it stops'),
    'impulse_step': (0, 'prediction that gets the impulse (0 = none)'),
    'impulse_amplitude': (15.0, 'impulse, cm/s'),
    'composed': (False, 'encoder and Nav-HTM node in one process'),
    'bag': ('', 'record the run into this bag directory (empty = no recording)'),
}


def graph(a: dict) -> list:
    """The graph's NodeProcess specs for the typed launch arguments ``a``."""
    return online_graph(a['model'], seed=a['seed'], max_steps=a['max_steps'],
                        impulse_step=a['impulse_step'],
                        impulse_amplitude=a['impulse_amplitude'], composed=a['composed'],
                        bag=a['bag'] or None, namespace=a['namespace'])


def generate_launch_description():
    return launch_description(ARGUMENTS, graph)
