"""Synaptic motion recall over DDS in the lockstep sim: sim_bridge (the arm), arm_guide (the
experimenter's sine on the biceps_longus setpoint), arm_htm and bag_record, each its own
process.  The node learns the sine online from the setpoint the muscle reports; at the switch
time learning goes off and its 1-step prediction drives the motor (closed loop through the
bridge); the recalled setpoints follow the sine's dynamics, in runs of at least half a period.

Needs the installed executables (``colcon build`` then ``source install/setup.bash``, or
``colcon test``); skips when the package cannot be found the way ``ros2 run`` finds it.
"""
import numpy as np
import pytest

pytest.importorskip('rclpy')
pytest.importorskip('sensorimotor_interfaces.msg')

from arm_conditioning import analysis as an  # noqa: E402
from applications.arm_experiments import LiveRun  # noqa: E402
from arm_conditioning.model import ArmModelConfig, FieldEncoding  # noqa: E402
from sensorimotor_common.process_graph import executable_path, ProcessGraphError  # noqa: E402

pytestmark = pytest.mark.system
TEACH = 30.0          # s of the sine learned online
RECALL = 6.0          # s of recall
PERIOD = 80           # steps of the experimenter's sine (1.6 s)


@pytest.fixture(scope='module')
def recall_run(tmp_path_factory):
    try:
        executable_path('arm_htm')
    except ProcessGraphError as exc:
        pytest.skip(f'installed executables not found: {exc}')
    out = tmp_path_factory.mktemp('arm_recall')
    fields = out / 'fields.yaml'
    # the plain TM learns the sine within 30 s; the setpoint spans rest +- 15 mm
    ArmModelConfig(fields=(FieldEncoding('biceps_longus.setpoint', -0.002, 0.035, n=396),),
                   predicted_field='biceps_longus.setpoint', tm='plain').write(fields)
    run = LiveRun('recall', out, 'sine_setpoint', 4, TEACH + RECALL,
                  {'fields_file': str(fields), 'learn': True, 'learn_until': TEACH,
                   'recall_from': TEACH, 'setpoint_min': -0.002, 'setpoint_max': 0.035},
                  guide={'teach_until': TEACH}, log=lambda *_: None)
    return run.recording(timeout=600), run


def test_every_step_was_run_and_answered(recall_run):
    rec, run = recall_run
    steps = int(round((TEACH + RECALL) / 0.02))
    # every observation from t = 0 (the bridge waits for both readers of each sensor stream)
    assert len(rec) == steps + 1 and rec.stamps_ns[0] == 0 and rec.dropped == 0
    P = rec.predictions
    assert P is not None and np.isfinite(P['raw'][-1]).all()
    assert P['answered'].all()                 # arm_htm predicted every step, the first too
    t = rec.times
    assert P['learning'][t < TEACH - 0.05].all() and not P['learning'][t > TEACH + 0.05].any()
    assert P['recall'][t > TEACH + 0.05].all() and not P['recall'][t < TEACH - 0.05].any()
    assert 'not run' not in run.node_summary


def test_the_prediction_drives_the_motor_and_continues_the_sine(recall_run):
    rec, _ = recall_run
    y = rec.column('biceps_longus.setpoint')
    i0 = int(np.searchsorted(rec.times, TEACH - 1e-6))
    P = rec.predictions
    k = P['steps'].index(1)
    # closed loop: from the switch on, the setpoint in force is the node's last prediction
    np.testing.assert_allclose(y[i0 + 2:], P['raw'][i0 + 1:-1, k], atol=1e-9)
    sine = an.SineDynamics.fit(y[i0 - 4 * PERIOD:i0], PERIOD)
    assert 0.01 < sine.amplitude < 0.02
    # the recalled setpoints follow the learned sine for most of the recall, in runs of at
    # least half a period (a wrong step can throw it to another phase of the pattern)
    runs = an.pattern_runs(y[i0:], sine)
    assert runs and max(n for _, n in runs) >= PERIOD // 2
    assert sum(n for _, n in runs) >= 0.5 * (y.size - i0)
