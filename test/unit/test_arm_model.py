"""The Myorobotics muscle model without a simulator: spring, geometry, tendon, ganglion, kernel."""
import math

import numpy as np
import pytest

from sim_bridge.worlds import arm_model as M
from sim_bridge.worlds._arm_kernels import muscle_substep
from sim_bridge.worlds.arm_model import (FORCE, MUSCLE_NAMES, POSITION, REST_POSE,
                                         MuscleCommand, MuscleModel, MuscleState,
                                         TriangularSpring, balance_pretension,
                                         default_geometry)

N = len(MUSCLE_NAMES)
SPRING = TriangularSpring()


def test_eleven_units_eight_around_the_shoulder_and_the_upper_arm_trio():
    assert N == 11
    assert sum(n.startswith('cuff_') for n in MUSCLE_NAMES) == 8
    assert MUSCLE_NAMES[8:] == ('biceps_brevis', 'biceps_longus', 'triceps')


def test_spring_force_is_zero_when_slack_and_rises_progressively():
    assert SPRING.force(np.array([-0.01, -1e-9, 0.0])).tolist() == [0.0, 0.0, 0.0]
    e = np.linspace(1e-5, SPRING.end_stop[0] * 1.2, 2000)
    f = SPRING.force(e)
    assert np.all(np.diff(f) > 0), 'force rises with elongation'
    k = SPRING.stiffness(e)
    assert np.all(np.diff(k[e < SPRING.end_stop[0]]) > 0), 'stiffness rises (progressive)'
    # the figures the docstring quotes
    assert SPRING.stiffness(1e-6) == pytest.approx(2170, rel=0.02)
    assert SPRING.stiffness(SPRING.elongation(40.0)) == pytest.approx(3600, rel=0.05)
    assert SPRING.stiffness(SPRING.elongation(150.0)) == pytest.approx(25000, rel=0.05)
    assert SPRING.end_stop[1] > 250.0           # stronger than the largest force setpoint


def test_spring_stiffness_is_the_derivative_and_elongation_the_inverse():
    e = np.linspace(0.001, 0.034, 40)
    h = 1e-7
    numeric = (SPRING.force(e + h) - SPRING.force(e - h)) / (2 * h)
    assert SPRING.stiffness(e) == pytest.approx(numeric, rel=1e-4)
    f = np.array([0.0, 1.0, 35.0, 120.0, 290.0, 400.0])
    assert SPRING.force(SPRING.elongation(f)) == pytest.approx(f, abs=1e-6)
    assert SPRING.elongation(np.array([0.0]))[0] == 0.0


def test_moment_arms_are_minus_the_path_derivative():
    g = default_geometry()
    rng = np.random.default_rng(0)
    for _ in range(20):
        q = np.asarray(REST_POSE) + rng.uniform(-0.5, 0.5, 4)
        q[3] = rng.uniform(0.05, 2.5)
        _, arms = g.evaluate(q)
        for j in range(4):
            dq = np.zeros(4)
            dq[j] = 1e-6
            numeric = -(g.evaluate(q + dq)[0] - g.evaluate(q - dq)[0]) / 2e-6
            assert arms[:, j] == pytest.approx(numeric, abs=1e-8)


def test_biceps_moment_arm_grows_from_straight_to_ninety_degrees_like_a_humans():
    g = default_geometry()
    for name in ('biceps_brevis', 'biceps_longus'):
        i = MUSCLE_NAMES.index(name)
        straight = g.evaluate(np.array([0.1, 0.1, 0.0, 0.0]))[1][i, 3]
        right = g.evaluate(np.array([0.1, 0.1, 0.0, math.pi / 2]))[1][i, 3]
        assert 0.007 < straight < 0.012 and 0.038 < right < 0.047
    tri = MUSCLE_NAMES.index('triceps')
    arms = [g.evaluate(np.array([0.1, 0.1, 0.0, q]))[1][tri, 3] for q in (0.0, 1.0, 2.0)]
    assert arms == pytest.approx([M.TRICEPS_ELBOW_ARM] * 3, rel=3e-3)


def test_cuff_units_pull_towards_their_side_and_centre_the_arm():
    g = default_geometry()
    _, arms = g.evaluate(np.asarray(REST_POSE))
    front, lateral = MUSCLE_NAMES.index('cuff_anterior'), MUSCLE_NAMES.index('cuff_lateral')
    assert arms[front, M.FLEXION] > 0.03 and abs(arms[front, M.ABDUCTION]) < 1e-12
    assert arms[lateral, M.ABDUCTION] > 0.03 and abs(arms[lateral, M.FLEXION]) < 1e-12
    assert np.all(arms[:8, M.ELBOW] == 0.0)
    # constant, equal tendon forces: the torque turns the arm back towards the rest pose
    f = np.full(N, 40.0)
    for j in range(3):
        dq = np.zeros(4)
        dq[j] = 0.2
        up = g.evaluate(np.asarray(REST_POSE) + dq)[1][:8].T @ f[:8]
        down = g.evaluate(np.asarray(REST_POSE) - dq)[1][:8].T @ f[:8]
        assert up[j] < down[j]


def _model():
    g = default_geometry()
    path, _ = g.evaluate(np.asarray(REST_POSE))
    return MuscleModel(g, tendon_constant=path.copy())


def _state(m, mode=POSITION):
    return MuscleState(np.asarray(m, float).copy(), np.zeros(N), np.zeros(N),
                       np.full(N, mode, dtype=np.int64), np.asarray(m, float).copy())


def test_a_tendon_never_pushes():
    model = _model()
    rng = np.random.default_rng(1)
    for _ in range(200):
        st = _state(rng.uniform(-0.05, 0.05, N), mode=int(rng.integers(0, 2)))
        st.motor_velocity = rng.normal(0.0, 0.3, N)
        q = np.asarray(REST_POSE) + rng.uniform(-0.6, 0.6, 4)
        qd = rng.normal(0.0, 3.0, 4)
        _, tendon, _, e = model.substep(st, q, qd, 0.001)
        assert np.all(tendon >= 0.0)
        assert np.all(tendon[e <= 0.0] == 0.0)
    # fully slack units contribute no torque at all: only the joint damping is left
    st = _state(np.full(N, -0.04))
    torque, tendon, _, _ = model.substep(st, np.asarray(REST_POSE), np.ones(4), 0.001)
    assert np.all(tendon == 0.0)
    assert torque == pytest.approx(-np.asarray(M.JOINT_DAMPING))


def test_force_rises_with_elongation_through_the_motor():
    model = _model()
    forces = []
    for wound in (0.0, 0.005, 0.010, 0.020, 0.030):
        st = _state(np.full(N, wound))
        _, tendon, _, _ = model.substep(st, np.asarray(REST_POSE), np.zeros(4), 0.001)
        forces.append(tendon[0])
    assert forces[0] == 0.0 and np.all(np.diff(forces) > 0)


def test_position_loop_holds_a_setpoint_against_the_tendon():
    model = _model()
    st = _state(np.full(N, 0.0))
    st.setpoint[:] = 0.012
    for _ in range(3000):                        # 3 s at 1 kHz, joints held still
        _, tendon, _, _ = model.substep(st, np.asarray(REST_POSE), np.zeros(4), 0.001)
    assert st.motor_position == pytest.approx(np.full(N, 0.012), abs=2e-5)
    assert tendon == pytest.approx(SPRING.force(np.full(N, 0.012)), rel=1e-2)


def test_force_loop_winds_to_the_force_and_follows_a_moving_joint():
    model = _model()
    st = _state(np.full(N, 0.0), mode=FORCE)
    st.setpoint[:] = 40.0
    q = np.asarray(REST_POSE, float).copy()
    for _ in range(2000):
        _, tendon, fs, _ = model.substep(st, q, np.zeros(4), 0.001)
    assert fs == pytest.approx(np.full(N, 40.0), abs=0.05)
    m0 = st.motor_position.copy()
    bb = MUSCLE_NAMES.index('biceps_brevis')
    qd = np.array([0.0, 0.0, 0.0, 1.0])          # elbow flexes at 1 rad/s for 1 s
    worst = 0.0
    for _ in range(1000):
        q = q + qd * 0.001
        _, _, fs, _ = model.substep(st, q, qd, 0.001)
        worst = max(worst, abs(fs[bb] - 40.0))
    assert st.motor_position[bb] - m0[bb] > 0.025   # the biceps motor wound in after it
    assert worst < 5.0                               # while holding its force


def test_motor_speed_is_limited_by_its_torque_speed_line():
    model = _model()
    st = _state(np.zeros(N))
    st.setpoint[:] = 0.15
    peak = 0.0
    for _ in range(1000):
        model.substep(st, np.asarray(REST_POSE), np.zeros(4), 0.001)
        peak = max(peak, float(st.motor_velocity.max()))
    assert 0.1 < peak < model.motor.no_load_speed


def test_kernel_matches_the_reference_tick_by_tick():
    model = _model()
    args = model.kernel_arguments()
    rng = np.random.default_rng(2)
    a = _state(rng.uniform(0.0, 0.02, N))
    a.mode[:] = rng.integers(0, 2, N)
    a.setpoint[:] = np.where(a.mode == POSITION, rng.uniform(0.0, 0.03, N), 40.0)
    b = MuscleState(*(x.copy() for x in (a.motor_position, a.motor_velocity, a.integral,
                                          a.mode, a.setpoint)))
    out = (np.zeros(4), np.zeros(N), np.zeros(N), np.zeros(N))
    q = np.asarray(REST_POSE, float)
    for k in range(500):
        qd = np.array([0.3, -0.2, 0.5, 1.5]) * math.sin(k * 0.01)
        q = q + qd * 0.001
        ref = model.substep(a, q, qd, 0.001)
        muscle_substep(q, qd, 0.001, b.motor_position, b.motor_velocity, b.integral, b.mode,
                       b.setpoint, *args, *out)
        for x, y in zip(ref, out):
            assert y == pytest.approx(x, rel=1e-9, abs=1e-9)
    assert b.motor_position == pytest.approx(a.motor_position, abs=1e-12)


def test_pretension_balances_the_gravity_torque_with_taut_tendons():
    g = default_geometry()
    _, arms = g.evaluate(np.asarray(REST_POSE))
    need = np.array([0.3, -1.5, 0.0, 1.6])
    f = balance_pretension(arms, need)
    assert arms.T @ f == pytest.approx(need, abs=1e-9)
    assert np.all(f >= M.PRETENSION_MIN)
    with pytest.raises(ValueError, match='pretension'):
        balance_pretension(arms, np.array([0.0, 0.0, 0.0, 40.0]))


def test_muscle_commands_merge_later_wins():
    a = MuscleCommand(('triceps', 'biceps_longus'), (POSITION, POSITION), (0.01, 0.02))
    b = MuscleCommand(('biceps_longus',), (FORCE,), (30.0,))
    m = a.merged(b)
    assert dict(zip(m.names, zip(m.modes, m.setpoints))) == {
        'triceps': (POSITION, 0.01), 'biceps_longus': (FORCE, 30.0)}
    assert a.merged(MuscleCommand()) is a and MuscleCommand().merged(b) is b


def test_forward_kinematics_of_the_hanging_and_the_bent_arm():
    s = np.asarray(M.SHOULDER_POSITION)
    elbow, wrist = M.forward_kinematics([0.0, 0.0, 0.0, 0.0])
    assert elbow == pytest.approx(s - [0, 0, 0.30]) and wrist == pytest.approx(s - [0, 0, 0.58])
    _, wrist = M.forward_kinematics([0.0, 0.0, 0.0, math.pi / 2])
    assert wrist == pytest.approx(s + [0.28, 0, -0.30])        # forearm forward
    _, wrist = M.forward_kinematics([0.0, 0.0, 0.5, math.pi / 2])
    assert wrist[1] > 0.1                                       # internal rotation: to +y
    _, wrist = M.forward_kinematics([0.3, 0.0, 0.0, 0.0])
    assert wrist[1] < -0.1                                      # abduction: away from the body
