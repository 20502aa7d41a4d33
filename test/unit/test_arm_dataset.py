"""Arm recordings as arrays: the committed demonstrations read back step by step."""
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip('sensorimotor_interfaces.msg')

from arm_conditioning.dataset import ArmRecording  # noqa: E402
from arm_conditioning.fields import field_unit, first_bad_field, step_fields  # noqa: E402

BAGS = Path(__file__).resolve().parents[2] / 'bags'


def test_the_sine_demonstration_reads_as_fields_of_every_step():
    rec = ArmRecording.from_bag(BAGS / 'arm_sine_setpoint')
    assert len(rec) == 6001 and rec.dropped == 0
    assert np.all(np.diff(rec.stamps_ns) == 20_000_000)
    for name in ('elbow.position', 'biceps_longus.setpoint', 'triceps.force',
                 'stimulus_knob.position', 'shoulder_flexion.velocity'):
        assert rec.column(name).shape == (6001,) and np.isfinite(rec.column(name)).all()
    y = rec.column('biceps_longus.setpoint')
    assert 0.012 < np.ptp(y[:5000]) / 2 < 0.018          # the 15 mm sine
    assert rec.predictions is None and not rec.hand_active.any()
    with pytest.raises(ValueError, match='no field'):
        rec.column('elbow.colour')
    part = rec.slice(100, 200)
    assert len(part) == 100 and part.column('elbow.position')[0] == rec.column(
        'elbow.position')[100]


def test_step_fields_names_and_checks():
    class JS:
        name = ['elbow']
        position = [0.5]
        velocity = [0.1]

    class Bad(JS):
        velocity = [0.1, 0.2]
    values = step_fields(JS(), None, None)
    assert values == {'elbow.position': 0.5, 'elbow.velocity': 0.1}
    assert first_bad_field(values, ['elbow.position']) is None
    assert first_bad_field({'a': float('nan')}, ['a']) == 'a'
    assert first_bad_field({}, ['b']) == 'b'
    with pytest.raises(ValueError, match='2 values for 1 names'):
        step_fields(Bad(), None, None)
    assert field_unit('biceps_longus.force') == 'N' and field_unit('x.colour') == ''
