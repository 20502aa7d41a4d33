"""The arm HTM graph, described once: the live lockstep graph of the arm experiments.

``htm_graph`` gives its nodes as :class:`~sensorimotor_common.process_graph.NodeProcess`
specs, in start order: the recorder (first, so it misses nothing), ``arm_htm`` (managed:
configured, which loads the model and compiles its kernels, and activated before anything
moves), the guide (the person and the experimenter) and the lockstep bridge with the
Myorobotics arm (last: it waits for the three command publishers, the guide's two and the HTM
node's, and for two readers of each sensor stream, the HTM node and the recorder, so the
recording holds every step).  The sensor streams are offered, read and recorded reliably, as in
the demonstration graph (:mod:`applications.arm_graph`).  ``arm_experiments`` runs these specs
as processes (``LiveRun``); ``launch/arm_htm.launch.py`` launches the same specs
(``sensorimotor_common.graph_launch``); ``test/system/test_executables.py`` checks they agree.
Pure data: importing this module loads no ROS.
"""
from __future__ import annotations

import math

from sensorimotor_common import topics

from arm_conditioning.model import CONTROL_PERIOD

# what every live run records (relative names: the recorder's namespace)
RECORDED_TOPICS = tuple(t.name for t in (
    topics.ARM_JOINT_STATES, topics.ARM_MUSCLE_STATES, topics.ARM_STIMULUS,
    topics.ARM_MUSCLE_COMMAND, topics.ARM_GUIDANCE, topics.ARM_PREDICTION))


# arm_htm learns from every step: it reads the sensor streams reliably too (a best-effort
# reader can lose the first observation while it is still matching the bridge's writers)
RELIABLE_READER = {
    f'qos_overrides.{t.path}.subscription.{policy}': value
    for t in (topics.ARM_JOINT_STATES, topics.ARM_MUSCLE_STATES, topics.ARM_STIMULUS)
    for policy, value in (('reliability', 'reliable'), ('depth', 100))}


def htm_graph(bag: str, scenario: str, seed: int, duration: float, htm: dict,
              guide: dict | None = None, namespace: str = '') -> list:
    """The graph for one live run of ``duration`` s of sim time: ``scenario`` and ``seed``
    of the guide and the world, ``htm`` the arm_htm parameters (``fields_file`` or
    ``model_file``, ``learn``, ``recall_from``, ...), ``guide`` more guide parameters, the
    run recorded into ``bag``."""
    from sensorimotor_common.process_graph import NodeProcess
    from applications.arm_graph import RECORD_QOS_FILE, RELIABLE_SENSORS
    from applications.corridor_graph import config_path
    steps = int(math.ceil(float(duration) / CONTROL_PERIOD - 1e-6))
    guide_params = {'use_sim_time': True, 'scenario': scenario, 'seed': int(seed),
                    'exit_when_finished': True, 'duration': float(duration),
                    'wait_for_command_subscribers': 2, **(guide or {})}
    return [
        NodeProcess('bag_recorder', 'bag_record', arguments=[
            '-o', str(bag), '--use-sim-time', '--header-stamp',
            '--qos-profile-overrides-path', config_path(RECORD_QOS_FILE), *RECORDED_TOPICS],
            ready=r'recording into', namespace=namespace),
        NodeProcess('arm_htm', 'arm_htm', params_files=[config_path('arm_htm.yaml')],
                    params={'use_sim_time': True, **RELIABLE_READER, **htm},
                    ready=r'arm_htm ready',
                    namespace=namespace, managed=True),
        NodeProcess('arm_guide', 'arm_guide', params_files=[config_path('arm_guide.yaml')],
                    params=guide_params, ready=r'arm_guide ready', namespace=namespace),
        NodeProcess('sim_bridge', 'sim_bridge', params_files=[config_path('sim_bridge.yaml')],
                    params={'world': 'arm', 'mode': 'lockstep', 'seed': int(seed),
                            'gui': False, 'duration': steps * CONTROL_PERIOD,
                            'wait_for_command_publishers': 3,   # the guide's two, arm_htm's
                            'wait_for_subscribers': 2,          # arm_htm and the recorder
                            'lockstep_timeout': 5.0, **RELIABLE_SENSORS},
                    ready=r'sim_bridge ready', namespace=namespace),
    ]
