"""The person and the experimenter at the arm (the arm-conditioning paper, 2018): seeded plans of
the four scenarios."""
import math

import numpy as np
import pytest

from sim_bridge import arm_guidance as G
from sim_bridge.arm_guidance import ArmGuide, CommandSender, run_scenario
from sim_bridge.worlds import world_description
from sim_bridge.worlds.arm_model import FORCE, POSITION, MuscleCommand


@pytest.fixture(scope='module')
def description():
    return world_description('arm', seed=0)


def _samples(guide, step=0.02):
    return [guide.at(k * step) for k in range(int(guide.duration / step) + 2)]


@pytest.mark.parametrize('scenario', G.SCENARIOS)
def test_a_seed_repeats_the_run_and_another_seed_does_not(description, scenario):
    a, b = ArmGuide(scenario, description, seed=5), ArmGuide(scenario, description, seed=5)
    assert a.describe() == b.describe()
    times = np.arange(0.0, a.duration, 0.37)
    assert [a.at(t) for t in times] == [b.at(t) for t in times]
    if scenario != 'sine_setpoint':               # the programmed sine has nothing random
        assert ArmGuide(scenario, description, seed=6).describe() != a.describe()


@pytest.mark.parametrize('scenario', ('lifts', 'stimulus_lifts'))
def test_lifts_are_single_lifts_of_60_to_90_degrees_with_pauses_of_0_to_5_s(description,
                                                                              scenario):
    for seed in range(4):
        guide = ArmGuide(scenario, description, seed=seed)
        lifts = guide.lifts
        amps = [math.degrees(x.amplitude) for x in lifts]
        assert min(amps) >= 60.0 and max(amps) <= 90.0
        assert np.std(amps) > 3.0                             # each lift varied
        starts = [x.onset for x in lifts]
        if scenario == 'stimulus_lifts':                      # the pause ends at the stimulus
            starts = [s.onset for s in guide.stimuli[:len(lifts)]]
        pauses = np.array(starts[1:]) - np.array([x.end for x in lifts[:-1]])
        assert pauses.min() >= 0.0 and pauses.max() <= 5.0
        assert pauses.max() - pauses.min() > 2.0              # random, not regular
    guide = ArmGuide('lifts', description, seed=0)
    assert 25 <= len(guide.lifts) <= 36                       # about 30 in 2.5 min (Fig. 8)
    assert ArmGuide('stimulus_lifts', description, seed=0).teach_until == 120.0
    assert 18 <= len(ArmGuide('stimulus_lifts', description, seed=0).lifts) <= 30


def test_a_stimulus_precedes_each_lift(description):
    guide = ArmGuide('stimulus_lifts', description, seed=1, stimulus_strength=0.7)
    teach = guide.stimuli[:len(guide.lifts)]
    for stim, lift in zip(teach, guide.lifts):
        lead = lift.onset - stim.onset
        assert G.STIMULUS_LEAD[0] <= lead <= G.STIMULUS_LEAD[1]
        # the turn starts first and overlaps the start of the lift slightly
        assert lift.onset < stim.end < lift.onset + 0.5
        assert stim.strength == 0.7 and 0.5 * 0.84 <= stim.peak <= 1.5 * 0.84
    samples = _samples(guide)
    for lift in guide.lifts:
        around = [s for s in samples if lift.onset - 0.3 < s.time < lift.onset + 0.3]
        assert max(s.knob_command for s in around) > 0.3
    # no knob turn in the middle of a lift (the overlap ends within its first half second)
    starts = [lift.onset for lift in guide.lifts]
    for s in samples:
        if s.activity == 'lift' and not any(0 <= s.time - t < 0.5 for t in starts):
            assert s.knob_command < 1e-6


def test_the_test_phase_turns_the_knob_alone_with_the_listed_strengths(description):
    guide = ArmGuide('stimulus_lifts', description, seed=2, teach_until=30.0,
                     test_strengths=(1.0, 0.4, 0.0, 1.0))
    assert all(x.end <= 29.0 for x in guide.lifts)
    test = [s for s in guide.stimuli if s.onset >= 30.0]
    assert [s.strength for s in test] == [1.0, 0.4, 0.0, 1.0]
    assert test[1].peak < 0.6 * test[0].peak and test[2].peak == 0.0
    samples = _samples(guide)
    after = [s for s in samples if 30.0 <= s.time < guide.duration]
    assert all(not s.hand_active and s.phase == 'test' for s in after)
    assert any(s.activity == 'stimulus' for s in after)
    assert guide.duration == pytest.approx(test[-1].end + G.TEST_WINDOW + G.TEST_GAP)
    modes = dict(zip(after[0].muscles.names, after[0].muscles.modes))
    assert modes['triceps'] == FORCE and modes['biceps_longus'] == POSITION
    teach = [s for s in samples if s.time < 30.0]
    assert all(s.hand_active for s in teach) and all(
        set(s.muscles.modes) == {FORCE} for s in teach)


def test_the_handshake_drifts_and_settles(description):
    early, late = [], []
    for seed in range(8):
        reps = ArmGuide('handshake', description, seed=seed).repetitions
        assert len(reps) >= 50                                # 120 s
        periods = np.array([r.period for r in reps])
        sizes = np.array([r.axes[0] for r in reps])
        centres = np.array([r.centre for r in reps])
        assert periods.std() > 0.02 and sizes.std() > 0.001 and centres[:, 2].std() > 0.002
        early.append(np.abs(np.diff(periods[:6])).mean())
        late.append(np.abs(np.diff(periods[-30:])).mean())
        assert abs(periods.mean() - G.HANDSHAKE_PERIOD) < 0.3
    assert np.mean(early) > 1.5 * np.mean(late)            # a person settles into the motion


def test_the_handshake_target_moves_smoothly(description):
    guide = ArmGuide('handshake', description, seed=3, duration=40.0)
    pts = np.array([s.hand_target for s in _samples(guide) if s.phase != 'end'])
    step = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    assert step.max() < 0.012                    # < 0.6 m/s at 50 Hz, no jump between reps
    assert np.abs(np.diff(step)).max() < 0.003
    assert np.allclose(pts[0], guide.rest_wrist)           # it starts at the resting wrist
    assert np.ptp(pts[:, 2]) > 0.08 and np.ptp(pts[:, 0]) > 0.05


def test_the_sine_setpoint_stops_after_teach_until(description):
    guide = ArmGuide('sine_setpoint', description, seed=0, teach_until=10.0)
    i = guide.muscle_names.index('biceps_longus')
    m0 = guide.rest_motor_position[i]
    values = [dict(zip(s.muscles.names, s.muscles.setpoints)) for s in _samples(guide)]
    sine = np.array([v['biceps_longus'] for v in values[:500]]) - m0
    assert sine.max() == pytest.approx(0.015, abs=1e-4) and sine.min() == pytest.approx(
        -0.015, abs=1e-4)
    crossings = np.nonzero(np.diff(np.sign(sine[1:])) > 0)[0]
    assert np.diff(crossings).mean() == pytest.approx(80.0, abs=1.0)   # 1.6 s period
    assert all('biceps_longus' not in v for v in values[500:])
    assert all(not s.hand_active for s in _samples(guide))


def test_the_sender_sends_only_changes():
    sender = CommandSender()
    a = MuscleCommand(('triceps', 'biceps_longus'), (POSITION, POSITION), (0.01, 0.02))
    assert sender.changes(a) == a
    assert len(sender.changes(a)) == 0
    b = MuscleCommand(('triceps', 'biceps_longus'), (POSITION, POSITION), (0.01, 0.03))
    assert sender.changes(b) == MuscleCommand(('biceps_longus',), (POSITION,), (0.03,))


def test_bad_arguments_are_refused(description):
    with pytest.raises(ValueError, match='unknown scenario'):
        ArmGuide('dance', description)
    with pytest.raises(ValueError, match='not an arm world'):
        ArmGuide('lifts', {'world': 'corridor'})
    with pytest.raises(ValueError, match='test_strengths'):
        ArmGuide('stimulus_lifts', description, test_strengths=(1.0, math.nan))
    with pytest.raises(ValueError, match='finite'):
        ArmGuide('lifts', description).at(math.nan)


def test_in_process_stream_has_the_lockstep_semantics():
    pairs = list(run_scenario('stimulus_lifts', 8.0, seed=4, teach_until=6.0))
    assert [round(o.time, 6) for o, _ in pairs[:3]] == [0.0, 0.02, 0.04]
    assert pairs[-1][0].time == pytest.approx(8.0)
    assert all(o.time == s.time for o, s in pairs)
    knob = max(o.knob_angle for o, _ in pairs)
    assert knob > 0.8
