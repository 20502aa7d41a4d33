"""The teleoperator stand-in (the Nav-HTM paper's hallway demonstration), alone and in the physics
world."""
import math

import numpy as np
import pytest

from sim_bridge.corridor_demonstrator import CorridorDemonstrator, turn_sequence
from sim_bridge.worlds import world_description
from sim_bridge.worlds.corridor import (
    BASE_RADIUS, CABINET_FRONT, CHAIR_FRONT, CLOSED_DOOR_FACE, CROSS_WALL_X, DOOR_WIDTH,
    ROUTE_Y, BaseCommand, CorridorWorld, pb)

LINEAR_SET = {0.0, 0.1, -0.1, 0.2, -0.2}
ANGULAR_SET_DEG = {0.0, 5.0, -5.0, 10.0, -10.0, 20.0, -20.0}


@pytest.fixture(scope='module')
def description():
    return world_description('corridor', seed=0)


def _unicycle_run(description, seed, start=(0.0, 0.0, 0.0), vary_timing=False):
    """The policy on an ideal unicycle (no physics): poses and commands."""
    demo = CorridorDemonstrator(description, seed, vary_timing=vary_timing)
    x, y, yaw = start
    t, poses, cmds = 0.0, [start], []
    while not demo.demonstration_finished((x, y, yaw), t):
        c = demo.command((x, y, yaw), t)
        yaw_mid = yaw + 0.5 * c.angular
        x, y = x + c.linear * math.cos(yaw_mid), y + c.linear * math.sin(yaw_mid)
        yaw = (yaw + c.angular + math.pi) % (2 * math.pi) - math.pi
        t += 1.0
        poses.append((x, y, yaw))
        cmds.append(c)
    return demo, poses, cmds


def _first(demo, leg, phase):
    return next(i for i, (_, lg, ph, _) in enumerate(demo.log) if lg == leg and ph == phase)


def _roi_min(obs):
    """Minimal depth in the paper's ROI (the central 64x48 of 640x480, i.e. 10 % a side), m."""
    if obs.depth is None:
        return None
    h, w = obs.depth.shape
    dh, dw = max(1, round(h * 0.05)), max(1, round(w * 0.05))
    return float(obs.depth[h // 2 - dh:h // 2 + dh, w // 2 - dw:w // 2 + dw].min())


@pytest.fixture(scope='module', params=[0, 1])
def physics_run(request):
    """A whole demonstration in the pybullet world, from reset to finish."""
    seed = request.param
    cid = pb.connect(pb.DIRECT)
    try:
        world = CorridorWorld(cid, seed=seed)
        render = seed == 0                     # one run renders every sample, as the bridge
        obs = world.reset(seed)
        demo = CorridorDemonstrator(world.describe(), seed)
        poses, cats, cmds, roi = [obs.true_pose], [obs.category], [], [_roi_min(obs)]
        while not demo.demonstration_finished(obs.true_pose, obs.time):
            cmd = demo.command(obs.true_pose, obs.time)
            obs = world.step(cmd, render=render)
            poses.append(obs.true_pose)
            cats.append(obs.category)
            cmds.append(cmd)
            roi.append(_roi_min(obs) if render else None)
        return {'seed': seed, 'demo': demo, 'poses': np.array(poses), 'cats': cats,
                'cmds': cmds, 'collisions': list(world.collisions), 'roi_min': roi}
    finally:
        pb.disconnect(cid)


# --- the policy alone --------------------------------------------------------------------
def test_kinematic_run_stops_just_inside_the_40_cm_line(description):
    demo, poses, cmds = _unicycle_run(description, seed=0)
    assert not demo.timed_out and 130 <= len(cmds) <= 150
    x, y, _ = poses[_first(demo, 'closed_door', 'pause')]
    assert 0.30 - 1e-9 <= CLOSED_DOOR_FACE - x <= 0.40 and abs(y) < 0.02
    x, y, _ = poses[_first(demo, 'chair', 'pause')]
    assert 0.30 - 1e-9 <= y - CHAIR_FRONT <= 0.40
    x, y, yaw = poses[-1]
    assert 0.30 - 1e-9 <= CABINET_FRONT - x <= 0.40


def test_commands_are_joystick_steps_within_the_papers_range(description):
    for seed in range(3):
        _, _, cmds = _unicycle_run(description, seed, start=(0.03, -0.04, math.radians(3)))
        for c in cmds:
            assert round(c.linear, 9) in LINEAR_SET
            assert round(math.degrees(c.angular), 6) in ANGULAR_SET_DEG
            assert abs(c.linear) <= 0.5 and abs(c.angular) <= math.radians(50)


def test_default_timing_is_the_same_for_every_seed(description):
    runs = [_unicycle_run(description, seed)[2] for seed in range(4)]
    assert all(tuple(c) == tuple(runs[0]) for c in runs[1:])
    demo = _unicycle_run(description, 0)[0]
    # the fixed turn sequences: right at the closed door, left at the chair, 90 deg each
    for leg, sign in (('closed_door', -1.0), ('chair', 1.0)):
        turn = [math.degrees(c.angular) for _, lg, ph, c in demo.log
                if lg == leg and ph == 'turn']
        assert turn == pytest.approx([sign * d for d in (20, 20, 20, 20, 10)])
    # two stop commands before each turn, two plus a wait of three at the cabinet
    for leg, n in (('closed_door', 2), ('chair', 2), ('cabinet', 5)):
        stops = [c for _, lg, ph, c in demo.log if lg == leg and ph in ('pause', 'wait')]
        assert len(stops) == n and all(c.linear == 0 and c.angular == 0 for c in stops)


def test_turn_sequence_covers_the_angle_in_joystick_steps():
    for deg in (90, -90, 45, 30, 5, 0):
        seq = turn_sequence(math.radians(deg))
        assert sum(math.degrees(w) for w in seq) == pytest.approx(deg)
        assert all(round(abs(math.degrees(w))) in (5, 10, 20) for w in seq)


def test_seed_varies_the_timing_but_not_the_route(description):
    lengths, sequences = set(), set()
    for seed in range(8):
        demo, poses, cmds = _unicycle_run(description, seed, vary_timing=True)
        assert 130 <= len(cmds) <= 150
        assert 0.30 - 1e-9 <= CABINET_FRONT - poses[-1][0] <= 0.40
        lengths.add(len(cmds))
        sequences.add(tuple((c.linear, c.angular) for c in cmds))
    assert len(lengths) > 1 and len(sequences) > 4
    again = _unicycle_run(description, 3, vary_timing=True)[2]
    assert tuple((c.linear, c.angular) for c in again) in sequences     # seeded, repeatable


def test_same_time_returns_the_same_command_and_time_cannot_go_back(description):
    demo = CorridorDemonstrator(description, 0)
    first = demo.command((0.0, 0.0, 0.0), 0.0)
    assert demo.command((0.5, 0.0, 0.0), 0.0) == first
    assert demo.commands_issued == 1
    demo.command((0.1, 0.0, 0.0), 1.0)
    with pytest.raises(ValueError, match='backwards'):
        demo.command((0.1, 0.0, 0.0), 0.5)


@pytest.mark.parametrize('pose, t', [((float('nan'), 0.0, 0.0), 0.0), ((0.0, 0.0, 0.0), math.inf)])
def test_rejects_non_finite_input(description, pose, t):
    with pytest.raises(ValueError, match='finite'):
        CorridorDemonstrator(description, 0).command(pose, t)


def test_rejects_a_description_without_a_route():
    with pytest.raises(ValueError, match='route'):
        CorridorDemonstrator({'world': 'corridor'}, 0)


# --- the whole demonstration under the physics ----------------------------------------------
def test_run_takes_about_140_samples(physics_run):
    demo = physics_run['demo']
    assert not demo.timed_out and demo.behaviour == 'done'
    assert 130 <= len(physics_run['cmds']) <= 150


def test_no_collision_with_walls_door_frames_or_objects(physics_run):
    assert physics_run['collisions'] == []


def test_passes_through_the_open_door_opening(physics_run):
    p = physics_run['poses']
    i = int(np.argmax(p[:, 0] > CROSS_WALL_X))
    a = (CROSS_WALL_X - p[i - 1, 0]) / (p[i, 0] - p[i - 1, 0])
    y = p[i - 1, 1] + a * (p[i, 1] - p[i - 1, 1])
    assert abs(y) < DOOR_WIDTH / 2 - BASE_RADIUS - 0.05      # 5 cm clear of the frame
    assert abs(p[i, 2]) < math.radians(8)


def test_stops_40_cm_before_the_closed_door_then_turns_right(physics_run):
    demo, p, cmds = physics_run['demo'], physics_run['poses'], physics_run['cmds']
    k = _first(demo, 'closed_door', 'pause')
    # distance from the base centre (= camera optical centre) to the door's face
    assert CLOSED_DOOR_FACE - p[k, 0] == pytest.approx(0.40, abs=0.10)
    assert abs(p[k, 1]) < 0.15
    assert cmds[k] == BaseCommand(0.0, 0.0)
    assert np.hypot(*(p[k + 1, :2] - p[k, :2])) < 0.01       # standing still
    turn = [c.angular for (_, lg, ph, _), c in zip(demo.log, cmds)
            if lg == 'closed_door' and ph == 'turn']
    assert turn and all(w < 0 for w in turn)                 # right (clockwise)
    j = _first(demo, 'chair', 'drive')
    assert p[j, 2] == pytest.approx(-math.pi / 2, abs=math.radians(6))


def test_turns_left_40_cm_from_the_chair(physics_run):
    demo, p, cmds = physics_run['demo'], physics_run['poses'], physics_run['cmds']
    k = _first(demo, 'chair', 'pause')
    assert p[k, 1] - CHAIR_FRONT == pytest.approx(0.40, abs=0.10)
    turn = [c.angular for (_, lg, ph, _), c in zip(demo.log, cmds)
            if lg == 'chair' and ph == 'turn']
    assert turn and all(w > 0 for w in turn)                 # left (counter-clockwise)
    assert sum(turn) == pytest.approx(math.pi / 2, abs=math.radians(10))
    j = _first(demo, 'cabinet', 'drive')
    assert p[j, 2] == pytest.approx(0.0, abs=math.radians(6))


def test_ends_in_front_of_the_cabinet(physics_run):
    x, y, yaw = physics_run['poses'][-1]
    assert CABINET_FRONT - x == pytest.approx(0.40, abs=0.10)
    assert abs(y - ROUTE_Y) < 0.15 and abs(yaw) < math.radians(6)
    assert physics_run['cats'][-1] == 'cabinet'
    assert physics_run['cmds'][-1] == BaseCommand(0.0, 0.0)


def test_camera_meets_the_objects_in_the_route_order(physics_run):
    runs = [c for i, c in enumerate(physics_run['cats'])
            if i == 0 or c != physics_run['cats'][i - 1]]
    assert runs == ['background', 'open_door', 'background', 'closed_door', 'background',
                    'chair', 'background', 'cabinet']


def test_depth_bit_switches_on_exactly_at_the_stops(physics_run):
    """Zhang et al. (2018): the depth bit is set when the ROI's minimal depth is below 40 cm."""
    if physics_run['roi_min'][-1] is None:
        pytest.skip('this run does not render')
    demo, roi = physics_run['demo'], np.array(physics_run['roi_min'])
    stops = [_first(demo, leg, 'pause') for leg in ('closed_door', 'chair', 'cabinet')]
    for k in stops:
        assert roi[k] < 0.40 < roi[k - 1]
    bit = roi < 0.40
    moving = [i for i, c in enumerate(physics_run['cmds']) if c.linear > 0]
    assert not bit[moving].any()                        # never while driving on


# ---- the perception-driven operator -------------------------------------------------------

def test_operator_commands_are_a_function_of_the_perception_and_the_command_in_force(
        description):
    """Drive: 0.1 m/s on the leg's first period and below 0.80 m, 0.2 beyond; steer 0 / 5 / 10
    deg/s towards a landmark 0-3 / 3-8 / 8-20 deg off; stop below 0.45 m; stopped at the
    closed door: turn right at 20 deg/s until a landmark is in view; at the chair left; at the
    cabinet wait, then done.  Positions are never read."""
    from sim_bridge.corridor_demonstrator import CorridorOperator
    op = CorridorOperator(description, final_wait=2)
    deg = math.radians
    seq = [((5.0, 0.0), (0.1, 0.0)), ((5.0, 1.0), (0.2, 0.0)), ((5.0, 4.0), (0.2, deg(5))),
           ((5.0, -9.0), (0.2, -deg(10))), ((5.0, math.nan), (0.2, 0.0)),
           ((0.7, 0.0), (0.1, 0.0)), ((0.44, math.nan), (0.0, 0.0)),
           ((0.44, math.nan), (0.0, -deg(20))), ((0.6, math.nan), (0.0, -deg(20))),
           ((6.0, -12.0), (0.1, -deg(10))), ((6.0, 0.0), (0.2, 0.0)),
           ((0.4, math.nan), (0.0, 0.0)), ((0.4, math.nan), (0.0, deg(20))),
           ((4.0, 2.0), (0.1, 0.0)), ((0.3, math.nan), (0.0, 0.0)),
           ((0.3, math.nan), (0.0, 0.0)), ((0.3, math.nan), (0.0, 0.0))]
    behaviours = []
    for t, ((d, b), want) in enumerate(seq):
        cmd = op.command(float(t), d, b)
        assert (cmd.linear, cmd.angular) == pytest.approx(want), (t, d, b)
        behaviours.append(op.behaviour)
    assert op.demonstration_finished()
    assert behaviours[7] == 'closed_door:turn' and behaviours[9] == 'chair:drive'
    assert behaviours[-1] == 'done'
    assert op.command(float(len(seq) - 1), 9.0, 0.0) == op.command(float(len(seq) - 1), 0.1,
                                                                   0.0)   # same t: same
    with pytest.raises(ValueError, match='backwards'):
        op.command(0.0, 5.0, 0.0)


def test_operator_drives_the_route_of_a_varied_layout_in_the_physics_world():
    """The operator on what the camera shows completes the route in a layout-varied world
    (objects moved, chair turned) that no demonstration used."""
    from applications.nav_htm_closed_loop import route_completed, VARIANTS
    from sensorimotor_common.rgbd import landmark_bearing, roi_min_depth
    from applications.nav_htm_online import behaviours
    from sim_bridge.corridor_demonstrator import CorridorOperator
    cid = pb.connect(pb.DIRECT)
    try:
        world = CorridorWorld(cid, seed=151, **VARIANTS['layout'])
        obs = world.reset(151)
        op = CorridorOperator(world.describe())
        route = [[obs.time, *obs.true_pose]]
        while not op.demonstration_finished():
            cmd = op.command(obs.time, roi_min_depth(obs.depth),
                             landmark_bearing(obs.color, obs.depth))
            obs = world.step(cmd)
            route.append([obs.time, *obs.true_pose])
        got = behaviours(route, world.describe())
        assert not op.timed_out and not world.collisions
    finally:
        pb.disconnect(cid)
    assert route_completed(got), got
