"""The docking trial graph (Zhong et al. 2013) for ROS installs with ``ros2 launch``.

    ros2 launch sensorimotor_prediction docking_trials.launch.py model:=models/docking/lan \
        latency:=lan

The docking node and the lockstep docking bridge at QVGA: the very specs ``docking_trials_dds``
runs (``applications.docking_trials_dds.trial_graph``, turned into launch Nodes by
``sensorimotor_common.graph_launch``).  Trials are then started with ``/sim/reset``
(sensorimotor_interfaces/ResetTrial) and ``/docking/reset``.
"""
from applications.docking_trials_dds import trial_graph
from sensorimotor_common.graph_launch import launch_description

# name -> (default, description); the default's type is the argument's (and namespace:=)
ARGUMENTS = {
    'model': ('', 'folder of the DockingAgent model (required)'),
    'mode': ('predictive', 'predictive | reactive'),
    'latency': ('none', 'none | lan | wifi'),
    'seed': (1, 'seed of the first trial'),
    'learning': (False, 'trial learning (CACLA) on'),
}


def graph(a: dict) -> list:
    """The graph's NodeProcess specs for the typed launch arguments ``a``."""
    return trial_graph(a['model'], mode=a['mode'], latency=a['latency'], seed=a['seed'],
                       learning=a['learning'], namespace=a['namespace'])


def generate_launch_description():
    return launch_description(ARGUMENTS, graph)
