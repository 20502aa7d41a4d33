"""The shared diagnostics bookkeeping (sensorimotor_common.diagnostics.DiagnosticsCore)."""
import math

from sensorimotor_common.diagnostics import DiagnosticsCore, ERROR, OK, WARN


class Clock:
    def __init__(self):
        self.t = 100.0

    def __call__(self):
        return self.t


def test_step_times_rates_and_levels_over_the_window():
    clock = Clock()
    core = DiagnosticsCore(window=5.0, now=clock)
    assert core.level() == (OK, 'running')
    assert all(math.isnan(v) for v in core.step_times())
    for seconds in (0.002, 0.004, 0.003, 0.010):
        core.add_step(seconds)
        core.add_input('camera')
        clock.t += 1.0
    assert core.step_times() == (0.0035, 0.010)
    assert core.input_rate('camera') == 4 / 5.0
    core.add_rejection('frame of the wrong size')
    level, message = core.level()
    assert level == WARN and 'frame of the wrong size' in message
    clock.t += 6.0                                    # the rejection leaves the window
    assert core.level() == (OK, 'running') and core.rejections == {'frame of the wrong size': 1}
    assert core.input_rate('camera') == 0.0 and core.steps == 4
    core.error = 'cannot load the model'
    assert core.level() == (ERROR, 'cannot load the model')


def test_key_values_are_texts_in_a_stable_order():
    core = DiagnosticsCore(now=Clock())
    core.add_step(0.0015)
    core.add_input('record')
    core.add_rejection('stamp')
    core.model.update(learning=False, source='/m')
    core.values['trials'] = 3
    kv = dict(core.key_values())
    assert kv['step time median (ms)'] == '1.5' and kv['steps'] == '1'
    assert kv['inputs record'] == '1' and kv['rejected'] == '1' and kv['rejected: stamp'] == '1'
    assert kv['model learning'] == 'false' and kv['model source'] == '/m'
    assert kv['trials'] == '3'
    assert [k for k, _ in core.key_values()][:3] == ['step time median (ms)',
                                                      'step time worst (ms)', 'steps']
