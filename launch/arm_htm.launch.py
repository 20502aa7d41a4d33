"""The arm HTM graph (the arm-conditioning paper's live experiments) for ROS installs with ``ros2
launch``.

    ros2 launch sensorimotor_prediction arm_htm.launch.py fields_file:=FIELDS.yaml \
        scenario:=handshake seed:=2 duration:=60.0 output:=arm_htm_bag

The recorder, the arm HTM node (a managed node: the launch configures it, which loads the
model and compiles its kernels, and activates it once it is inactive), the guide and the
lockstep bridge with the Myorobotics arm: the very specs ``arm_experiments`` runs
(``applications.arm_htm_graph.htm_graph``, turned into launch actions by
``sensorimotor_common.graph_launch``; ``test/system/test_executables.py`` checks they agree).
``namespace:=/arm2`` moves the whole graph (and its /clock).  The guide and the bridge end
with the scenario; stop the rest with Ctrl-C.
"""
from applications.arm_htm_graph import htm_graph
from sensorimotor_common.graph_launch import launch_description

# name -> (default, description); the default's type is the argument's (and namespace:=)
ARGUMENTS = {
    'fields_file': ('', 'model config of a new model (the winner arm_field_search wrote)'),
    'model_file': ('', 'a saved arm model (.npz) instead of fields_file'),
    'scenario': ('handshake', 'handshake | lifts | stimulus_lifts | sine_setpoint'),
    'seed': (2, 'seed of the world and the guide'),
    'duration': (60.0, 's of sim time'),
    'learn': (True, 'learn online'),
    'recall_from': (-1.0, 'sim time, s, from which recall drives the muscle; < 0 = never'),
    'output': ('arm_htm_bag', 'bag directory to create'),
}


def graph(a: dict) -> list:
    """The graph's NodeProcess specs for the typed launch arguments ``a``."""
    htm = {'learn': a['learn'], 'recall_from': a['recall_from']}
    htm.update({k: a[k] for k in ('fields_file', 'model_file') if a[k]})
    return htm_graph(a['output'], a['scenario'], a['seed'], a['duration'], htm,
                     namespace=a['namespace'])


def generate_launch_description():
    return launch_description(ARGUMENTS, graph)
