"""TurtleBot 2 in an office corridor: the department-hallway experiment of the Nav-HTM paper.

Zhang et al. (2018), Results, "The case study on 'Department hallway dataset'": a human
tele-operates a
TurtleBot 2 with a Kinect on top through an office corridor; the robot starts beside a door,
goes through an open door, stops 40 cm in front of a closed door, turns, turns left 40 cm from
a chair and stops in front of a cabinet in an office room; RGB-D images and the odometry/gyro
motion data are sampled once a second (140 samples).  This module is the pure pybullet side of
that set-up (no ROS): the bridge node drives it through :class:`CorridorWorld`.

Layout (top view, roughly 3 characters per metre; world frame x east, y north, z up; walls
0.1 m thick and 2.5 m high; the robot R starts at the origin facing east)::

     y
     1  +==[S]================+===========+=====+
     0  |  R> . . . . . . . . ) . . . . . . . v [D]    [S] start door (north wall, x = 0)
    -1  +=====================+===========+   v |      )  open door in the wall at x = 6.0
    -2                                    |   v |     [D] closed door, face at x = 11.97
    -3                          side      |   v |
    -4                        corridor    |   v |
    -5                                    |   v +==============+
    -6                                    |   v |    office    |
    -7                                    |  [H]> . . . . .[K] |  [K] cabinet, face x = 16.08
    -8                                    +=====+              |  [H] chair, face y = -6.98
    -9                                          +==============+
       -1  0                  6          10    12             16.6   x

The route (R>, arrows): start at (0, 0) facing east beside the start door; drive 6 m east
through the open door; stop with the base centre 0.40 m in front of the closed door at the end
of the corridor (x = 11.57); turn right to face south; drive down the side corridor; stop with
the base centre 0.40 m in front of the chair at its end (y = -6.58) and turn left (east); drive
through the office's doorway and stop 0.40 m in front of the cabinet (x = 15.68).  About 22 m at
0.1-0.2 m/s plus four 90 degree turns at 20 deg/s: about 140 samples at 1 Hz.

Distances to objects ("0.40 m in front of") are measured in the plan view from the **base
centre** to the object's nearest face.  The camera's optical centre lies straight above the base
centre, so this is also what the Kinect depth reads on the optical axis at the stop: the paper's
depth bit ("minimal distance in the ROI below 40 cm") switches exactly there.  The robot front
(bumper, radius 0.177 m) is then 0.223 m from the face.  (The demonstrator stops as soon as it
has reached that line, so its stops land 0.30-0.40 m from the faces.)

Objects, each visually distinct at 160x120: the open door is a blue frame (and a blue leaf swung
open) with a dark opening: the far corridor behind it is unlit (dark grey walls, floor and
ceiling; the TinyRenderer has no lights, so "unlit" is in the colours), and the camera sees into
it with true depth; the closed door a brown panel with a darker casing and a golden handle; the
chair a red seat and back on black legs; the cabinet a tall grey box with four lighter drawer
fronts and dark handles.  Walls are beige, the floor a lightly checkered grey (1 m squares),
the ceiling off-white at 2.5 m.

Ground-truth ``category``: a 32x24 segmentation render of the central half (width and height)
of the view is counted per category, pixels whose line of sight passes through the open
doorway counting for the open door; the category with most pixels wins if it covers 35 % of
the region, else 'background'.  Along the route this gives background, open door (from about
4 m), background, closed door (from about 3.9 m), background, chair (from about 1.4 m),
background, cabinet (from about 3.3 m).

Robot: ``sim_bridge/models/turtlebot2.urdf`` (Kobuki base of 0.354 m diameter, wheels of radius
0.035 m and 0.230 m apart, frictionless casters, Kinect at 0.45 m).  The base is driven
physically: the commanded (v, w) goes through differential-drive inverse kinematics to wheel
velocity motors with a torque limit, and the wheels roll on the floor by contact.  Per run
(seeded) the two wheels carry small speed gains (``speed_noise``) and every control period a
small jitter; wheel odometry integrates the measured wheel joint velocities with seeded
per-period scale noise and a per-run calibration bias (``odom_noise``), so it drifts like a real
Kobuki; the gyro reads the base's yaw rate plus a per-run bias and white noise (``gyro_noise``).

Variation by seed (a real hallway never repeats a run): the start (``start_jitter``: by default
std 3 cm per axis and 2 deg, the demonstrations' worlds; :data:`VARIED_START` = 10 cm and 5 deg,
up to 30 cm and 15 deg; every draw cut at 3 std), the wheel gains and the sensor noise; with
``layout_jitter`` the objects move too (:class:`CorridorLayout`: the open door along its wall and
its wall along the corridor, the closed door along the end wall, the chair along and off the end
wall and turned by up to ``chair_turn``, the cabinet along and off the office wall), drawn from
their own stream of the seed, so the start and noise of a seed are the same with and without it;
``describe()['route']`` follows the moved objects (its ``layout`` entry holds the offsets).

The world receives its pybullet client id and never connects, disconnects or owns the loop
(the bullet_client / gym-pybullet-drones convention): the bridge calls :meth:`step` once per
control period.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass
import math
from pathlib import Path

import numpy as np
import pybullet as pb

from sim_bridge.worlds.camera import CameraIntrinsics
from sim_bridge.worlds._pybullet import quiet_stdout, remove_bodies, wrap_angle


MODEL_DIR = Path(__file__).resolve().parents[1] / 'models'
URDF_PATH = MODEL_DIR / 'turtlebot2.urdf'

# Kobuki limits (TurtleBot 2 data sheet; Zhang et al. 2018: "maximal translational and rotational
# velocities of TurtleBot 2 are 70 cm/s and 110 deg/s")
MAX_LINEAR = 0.70                     # m/s
MAX_ANGULAR = math.radians(110.0)     # rad/s
WHEEL_RADIUS = 0.035                  # m
WHEEL_SEPARATION = 0.230              # m
BASE_RADIUS = 0.177                   # m
WHEEL_TORQUE = 0.5                    # N m, motor torque limit per wheel
CAMERA_HEIGHT = 0.45                  # m, optical centre above the floor
KINECT_HFOV = 57.0                    # deg, horizontal field of view of the Kinect v1
CAMERA_NEAR = 0.20                    # m; beyond the robot's own plates, below every stop
CAMERA_FAR = 20.0                     # m; the building is 18 m long
MAX_IMAGE = (640, 480)
MAX_SHAPES = 16                       # pybullet's limit of shapes in one shape array
SOLVER_ITERATIONS = 20
TILE = 1.0                            # m, side of the floor squares (a checkerboard)

# The central image region whose dominant object gives the ground-truth category: the middle
# CATEGORY_ROI fraction of the width and of the height, rendered at CATEGORY_RES pixels.
CATEGORY_ROI = 0.5
CATEGORY_RES = (32, 24)
CATEGORY_MIN_SHARE = 0.35             # an object must cover this share of the region

STOP_DISTANCE = 0.40                  # m, base centre to the object's face (Zhang et al. 2018)

# --- layout constants (metres) -------------------------------------------------------------
WALL_T = 0.10
WALL_H = 2.50
CORRIDOR_Y = (-1.0, 1.0)              # inner faces of corridor 1 and 2
CORRIDOR_WEST = -1.0
CROSS_WALL_X = 6.0                    # centre of the wall holding the open door
DOOR_WIDTH = 0.90                     # clear opening of both doors
DOOR_HEIGHT = 2.00
END_WALL_X = 12.0                     # inner face of the wall holding the closed door
SIDE_X = (10.0, 12.0)                 # inner faces of the side corridor
SIDE_SOUTH = -7.5                     # inner face of the side corridor's end wall
OFFICE_X = (12.1, 16.6)
OFFICE_Y = (-9.0, -4.5)
CLOSED_DOOR_FACE = END_WALL_X - 0.03  # door panel surface
CHAIR_SIZE = (0.50, 0.50)
CABINET_DEPTH, CABINET_WIDTH, CABINET_HEIGHT = 0.50, 0.80, 1.60

ROUTE_X = CLOSED_DOOR_FACE - STOP_DISTANCE          # 11.57: side-corridor drive line
CHAIR_FRONT = SIDE_SOUTH + 0.02 + CHAIR_SIZE[1]      # -6.98
ROUTE_Y = CHAIR_FRONT + STOP_DISTANCE                # -6.58: office drive line
CABINET_FRONT = OFFICE_X[1] - CABINET_DEPTH - 0.02   # 16.08 (drawer fronts)
CABINET_STOP_X = CABINET_FRONT - STOP_DISTANCE       # 15.68
OFFICE_DOOR_WIDTH = 1.0
CHAIR_MAX_EAST = 0.05                                 # m; the chair's room towards the east wall
START_CUT = 3.0                                       # start jitter draws are cut at 3 std
VARIED_START = (0.10, math.radians(5.0))              # m, rad: std of the varied starts
VARIED_LAYOUT = 0.20                                  # m: objects up to this far off nominal

# RGB of every surface (pybullet's rgbaColor: opaque, alpha 1 added where used)
COLORS = {
    'wall': (0.86, 0.82, 0.72),
    'floor': (0.80, 0.80, 0.78),
    'floor_tile': (0.73, 0.73, 0.71),
    'ceiling': (0.94, 0.94, 0.92),
    'open_frame': (0.15, 0.32, 0.70),
    'open_leaf': (0.30, 0.48, 0.80),
    'wall_dim': (0.30, 0.31, 0.36),
    'floor_dim': (0.34, 0.34, 0.36),
    'floor_tile_dim': (0.30, 0.30, 0.32),
    'ceiling_dim': (0.28, 0.28, 0.30),
    'door_panel': (0.52, 0.30, 0.14),
    'door_casing': (0.32, 0.18, 0.08),
    'door_handle': (0.92, 0.78, 0.22),
    'chair_red': (0.85, 0.10, 0.10),
    'chair_legs': (0.05, 0.05, 0.05),
    'cabinet': (0.40, 0.42, 0.46),
    'drawer': (0.56, 0.59, 0.64),
    'drawer_handle': (0.12, 0.12, 0.14),
}


@dataclass(frozen=True)
class BaseCommand:
    """A base velocity command as /cmd_vel carries it (REP 103).

    linear : float, m/s, forward positive.  angular : float, rad/s, left (counter-clockwise)
    positive.
    """

    linear: float
    angular: float


@dataclass(frozen=True)
class CorridorLayout:
    """Where the movable objects stand, as offsets from the nominal layout (m, rad).

    open_door_y : the open door's centre along its wall (nominal 0).
    cross_wall_dx : the wall holding the open door, along the corridor (nominal x = 6.0).
    closed_door_y : the closed door's centre along the end wall (nominal 0).
    chair_dx : the chair's centre across the side corridor (nominal x = ROUTE_X).
    chair_dy : the chair's back off the side corridor's end wall (>= 0; nominal 2 cm).
    chair_yaw : the chair turned about its centre (nominal: facing north).
    cabinet_y : the cabinet's centre along the office's east wall (nominal ROUTE_Y).
    cabinet_dx : the cabinet's back off that wall (>= 0).
    """

    open_door_y: float = 0.0
    cross_wall_dx: float = 0.0
    closed_door_y: float = 0.0
    chair_dx: float = 0.0
    chair_dy: float = 0.0
    chair_yaw: float = 0.0
    cabinet_y: float = 0.0
    cabinet_dx: float = 0.0

    @classmethod
    def draw(cls, rng: np.random.Generator, jitter: float, chair_turn: float) -> 'CorridorLayout':
        """Offsets uniform within +-``jitter`` m (the chair across the corridor at most 5 cm
        towards the near wall; the chair and the cabinet off their walls by 0 .. ``jitter``)
        and the chair turned uniformly within +-``chair_turn`` rad."""
        u = [float(x) for x in rng.uniform(-1.0, 1.0, 8)]
        j = float(jitter)
        return cls(open_door_y=j * u[0], cross_wall_dx=j * u[1], closed_door_y=j * u[2],
                   chair_dx=min(j * u[3], CHAIR_MAX_EAST), chair_dy=j * 0.5 * (u[4] + 1.0),
                   chair_yaw=float(chair_turn) * u[5], cabinet_y=j * u[6],
                   cabinet_dx=j * 0.5 * (u[7] + 1.0))


@dataclass
class CorridorObservation:
    """What the robot senses after a step (Zhang et al. 2018: RGB-D image, odometry and gyro).

    Attributes
    ----------
    time : float
        s of sim time since reset.
    color : ndarray of uint8, shape (H, W, 3), or None
        RGB image; None when not rendered this step.
    depth : ndarray of float32, shape (H, W), or None
        Metric depth in metres along the optical axis (z-buffer depth, REP 118); +inf where
        nothing is within the far plane; None when not rendered.
    camera : CameraIntrinsics
    odom_pose : (x m, y m, yaw rad)
        Wheel-odometry dead reckoning with noise, in the odometry frame (the pose at reset).
    odom_twist : (v m/s, w rad/s)
        Base velocity measured by the wheel encoders (noisy), mean over the last 1/48 s.
    gyro_z : float
        rad/s, gyro yaw rate with bias and noise.
    true_pose : (x m, y m, yaw rad)
        Ground truth of base_link in the world frame.
    category : str
        Ground-truth label of what the camera mainly sees (one of CorridorWorld.CATEGORIES).
    applied : BaseCommand
        The command actually applied after clamping to the Kobuki limits.
    """

    time: float
    color: np.ndarray | None
    depth: np.ndarray | None
    camera: CameraIntrinsics
    odom_pose: tuple[float, float, float]
    odom_twist: tuple[float, float]
    gyro_z: float
    true_pose: tuple[float, float, float]
    category: str
    applied: BaseCommand


def depth_buffer_to_metric(buffer: np.ndarray, near: float, far: float) -> np.ndarray:
    """OpenGL depth-buffer values in [0, 1] -> metric z depth in metres (float32).

    z = far * near / (far - (far - near) * d); values at the far plane (d >= 1) become +inf.
    """
    d = np.asarray(buffer, dtype=np.float64)
    z = far * near / (far - (far - near) * d)
    z[d >= 1.0] = np.inf
    return z.astype(np.float32)


class CorridorWorld:
    """The department-hallway world of Zhang et al. 2018 on a pybullet client the caller owns.

    Parameters
    ----------
    client_id : int
        pybullet physics client (DIRECT or GUI) to build the world in.
    seed : int
        Seed of the run-to-run variation (start jitter, wheel gains, sensor noise).
    image_width, image_height : int
        Rendered image size, up to 640x480; the horizontal field of view stays 57 deg.
    odom_noise : float
        Relative std of each wheel's measured rotation per control period (the per-run
        calibration bias has a tenth of it).
    gyro_noise : float
        rad/s, std of the gyro's white noise (the per-run bias has a fifth of it).
    start_jitter : (float, float)
        Std of the start position (m, per axis) and yaw (rad), each draw cut at 3 std
        (default 3 cm and 2 deg; :data:`VARIED_START`: starts up to 30 cm and 15 deg off).
    speed_noise : float
        Std of the per-run speed gain of both wheels (each wheel adds a twentieth of it, and a
        quarter of it is drawn anew for each wheel every control period).
    layout_jitter : float
        m; the objects move by up to this much from the nominal layout, drawn per seed
        (:meth:`CorridorLayout.draw`); 0 = the nominal layout.
    chair_turn : float
        rad; with ``layout_jitter`` the chair is turned by up to this much.
    """

    name = 'corridor'
    control_period: float = 1.0
    physics_rate: float = 240.0
    CATEGORIES = ('background', 'open_door', 'closed_door', 'chair', 'cabinet')

    def __init__(self, client_id: int, seed: int = 0, image_width=160, image_height=120,
                 odom_noise=0.005, gyro_noise=0.005, start_jitter=(0.03, math.radians(2.0)),
                 speed_noise=0.02, layout_jitter=0.0, chair_turn=math.radians(20.0)):
        image_width, image_height = int(image_width), int(image_height)
        if not (8 <= image_width <= MAX_IMAGE[0] and 8 <= image_height <= MAX_IMAGE[1]):
            raise ValueError(f'image size must be between 8x8 and {MAX_IMAGE[0]}x{MAX_IMAGE[1]},'
                             f' got {image_width}x{image_height}')
        for label, value in (('odom_noise', odom_noise), ('gyro_noise', gyro_noise),
                             ('speed_noise', speed_noise), ('layout_jitter', layout_jitter),
                             ('chair_turn', chair_turn)):
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f'{label} must be finite and >= 0, got {value!r}')
        if layout_jitter > 0.30:
            raise ValueError(f'layout_jitter above 0.30 m leaves no room to pass, got '
                             f'{layout_jitter!r}')
        start_jitter = tuple(float(s) for s in start_jitter)
        if len(start_jitter) != 2 or not all(math.isfinite(s) and s >= 0 for s in start_jitter):
            raise ValueError(f'start_jitter must be (metres >= 0, radians >= 0), '
                             f'got {start_jitter!r}')
        self.client = int(client_id)
        self.seed = int(seed)
        self.odom_noise = float(odom_noise)
        self.gyro_noise = float(gyro_noise)
        self.start_jitter = start_jitter
        self.speed_noise = float(speed_noise)
        self.layout_jitter = float(layout_jitter)
        self.chair_turn = float(chair_turn)
        self.layout = CorridorLayout()
        self.camera = self._intrinsics(image_width, image_height)
        self._substep = 1.0 / self.physics_rate
        self._objects: list[dict] = []        # name, category, body ids, aabb
        self._category_of_body: dict[int, str] = {}
        self._name_of_body: dict[int, str] = {}
        self._static_bodies: list[int] = []
        self._robot: int | None = None
        self._configure_physics()
        self._build_scene(self.layout)
        self.reset(self.seed)

    # --- public API ------------------------------------------------------------------------
    def reset(self, seed: int | None = None) -> CorridorObservation:
        """Put the robot at the (jittered) start and zero the sensors; deterministic per seed."""
        if seed is not None:
            self.seed = int(seed)
        self._rng = np.random.default_rng(self.seed)
        rng = self._rng
        dx, dy = np.clip(rng.normal(0.0, 1.0, 2), -START_CUT, START_CUT) * self.start_jitter[0]
        dyaw = float(np.clip(rng.normal(0.0, 1.0), -START_CUT, START_CUT)) * self.start_jitter[1]
        self._start = (float(dx), float(dy), float(dyaw))
        layout = (CorridorLayout.draw(np.random.default_rng([self.seed, 2]), self.layout_jitter,
                                      self.chair_turn) if self.layout_jitter else CorridorLayout())
        if layout != self.layout:
            self._clear_scene()
            self._build_scene(layout)
        # per run: a common speed gain and a small left/right imbalance of the wheels
        self._wheel_gain = (1.0 + rng.normal(0.0, self.speed_noise)
                            + rng.normal(0.0, self.speed_noise / 20.0, 2))
        self._odom_bias = 1.0 + rng.normal(0.0, self.odom_noise / 10.0, 2)
        self._gyro_bias = float(rng.normal(0.0, self.gyro_noise / 5.0))
        self._load_robot(self._start)
        self._time = 0.0
        self._steps = 0
        self._noise_until = 0         # physics step at which the per-period noise is redrawn
        self._odom = np.zeros(3)
        self._odom_twist = (0.0, 0.0)
        self._applied = BaseCommand(0.0, 0.0)
        self.collisions: list[tuple[float, str]] = []   # (time s, object) contact starts
        self._touching: set[int] = set()
        # the gyro's white noise has its own stream, so that the motion does not depend on
        # how often the gyro is sampled
        self._gyro_rng = np.random.default_rng([self.seed, 1])
        self._gyro = self._gyro_bias + float(self._gyro_rng.normal(0.0, self.gyro_noise))
        self._set_wheels(0.0, 0.0)
        return self.observe(render=True)

    def step(self, command: BaseCommand, dt: float | None = None,
             render: bool = True) -> CorridorObservation:
        """Apply ``command`` for ``dt`` s of sim time (default control_period) and observe.

        The command is clamped to the Kobuki limits (|linear| <= 0.70 m/s, |angular| <= 110
        deg/s) and the clamped command is reported in ``applied``.  Raises ValueError for a
        non-finite command or a ``dt`` that is not a positive multiple of 1/physics_rate; the
        world is unchanged then.
        """
        try:
            linear, angular = float(command.linear), float(command.angular)
        except (AttributeError, TypeError, ValueError):
            raise ValueError(f'command must be a BaseCommand of two finite floats, '
                             f'got {command!r}') from None
        if not (math.isfinite(linear) and math.isfinite(angular)):
            raise ValueError(f'command must be finite, got linear={linear!r} '
                             f'angular={angular!r}')
        dt = self.control_period if dt is None else float(dt)
        n = dt * self.physics_rate
        if not (math.isfinite(n) and n >= 1.0 - 1e-9 and abs(n - round(n)) < 1e-6):
            raise ValueError(f'dt must be a positive multiple of 1/{self.physics_rate:g} s, '
                             f'got {dt!r}')
        n = int(round(n))
        applied = BaseCommand(min(max(linear, -MAX_LINEAR), MAX_LINEAR),
                              min(max(angular, -MAX_ANGULAR), MAX_ANGULAR))
        self._applied = applied
        rng = self._rng
        if self._steps >= self._noise_until:
            # the per-period noise is drawn once per control period of sim time, however the
            # caller slices time, so its statistics do not depend on dt
            self._jitter = 1.0 + rng.normal(0.0, self.speed_noise / 4.0, 2)
            self._odom_scale = self._odom_bias * (1.0 + rng.normal(0.0, self.odom_noise, 2))
            period = int(round(self.control_period * self.physics_rate))
            self._noise_until = (self._steps // period + 1) * period
        self._set_wheels(applied.linear, applied.angular, self._wheel_gain * self._jitter)
        scale = self._odom_scale
        window = max(1, int(round(self.physics_rate / 48.0)))
        sums = np.zeros(2)
        h = self._substep
        for i in range(n):
            pb.stepSimulation(physicsClientId=self.client)
            self._steps += 1
            (_, wl, _, _), (_, wr, _, _) = pb.getJointStates(
                self._robot, self._wheels, physicsClientId=self.client)
            v = 0.5 * WHEEL_RADIUS * (wl * scale[0] + wr * scale[1])
            w = WHEEL_RADIUS * (wr * scale[1] - wl * scale[0]) / WHEEL_SEPARATION
            # midpoint integration of the dead reckoning
            yaw_mid = self._odom[2] + 0.5 * w * h
            self._odom[0] += v * math.cos(yaw_mid) * h
            self._odom[1] += v * math.sin(yaw_mid) * h
            self._odom[2] = wrap_angle(self._odom[2] + w * h)
            if i >= n - window:
                sums += (v, w)
            self._check_contacts()
        self._odom_twist = (float(sums[0] / min(window, n)), float(sums[1] / min(window, n)))
        self._time = self._steps / self.physics_rate
        _, ang = pb.getBaseVelocity(self._robot, physicsClientId=self.client)
        self._gyro = (float(ang[2]) + self._gyro_bias
                      + float(self._gyro_rng.normal(0.0, self.gyro_noise)))
        return self.observe(render=render)

    def observe(self, render: bool = True) -> CorridorObservation:
        """The sensors now (no time advance, no noise drawn: repeated calls agree)."""
        eye, forward, up = self._camera_frame()
        color = depth = None
        if render:
            color, depth = self._render(eye, forward, up)
        return CorridorObservation(
            time=self._time, color=color, depth=depth, camera=self.camera,
            odom_pose=(float(self._odom[0]), float(self._odom[1]), float(self._odom[2])),
            odom_twist=self._odom_twist, gyro_z=self._gyro, true_pose=self.true_pose(),
            category=self._category(eye, forward, up), applied=self._applied)

    def set_pose(self, x: float, y: float, yaw: float) -> CorridorObservation:
        """Place the robot at rest at (x m, y m, yaw rad) in the world frame (scenario set-up).

        Odometry is not told: it keeps its value, as a real robot's would when carried.
        """
        if not all(math.isfinite(float(v)) for v in (x, y, yaw)):
            raise ValueError(f'pose must be finite, got {(x, y, yaw)!r}')
        c = self.client
        local = pb.getDynamicsInfo(self._robot, -1, physicsClientId=c)[3]
        orn = pb.getQuaternionFromEuler((0.0, 0.0, float(yaw)))
        rot = np.array(pb.getMatrixFromQuaternion(orn)).reshape(3, 3)
        com = np.array([float(x), float(y), 0.0]) + rot @ np.asarray(local)
        pb.resetBasePositionAndOrientation(self._robot, com.tolist(), orn, physicsClientId=c)
        pb.resetBaseVelocity(self._robot, [0, 0, 0], [0, 0, 0], physicsClientId=c)
        for j in self._wheels:
            pos = pb.getJointState(self._robot, j, physicsClientId=c)[0]
            pb.resetJointState(self._robot, j, pos, 0.0, physicsClientId=c)
        self._odom_twist = (0.0, 0.0)
        return self.observe(render=True)

    def true_pose(self) -> tuple[float, float, float]:
        """Ground-truth (x m, y m, yaw rad) of base_link in the world frame."""
        pos, orn = pb.getBasePositionAndOrientation(self._robot, physicsClientId=self.client)
        local = pb.getDynamicsInfo(self._robot, -1, physicsClientId=self.client)[3]
        rot = np.array(pb.getMatrixFromQuaternion(orn)).reshape(3, 3)
        origin = np.asarray(pos) - rot @ np.asarray(local)
        yaw = pb.getEulerFromQuaternion(orn)[2]
        return (float(origin[0]), float(origin[1]), float(yaw))

    def describe(self) -> dict:
        """JSON-able description: objects with poses and sizes, the route and its landmarks."""
        start = (self._start[0], self._start[1], self._start[2])
        return {
            'world': self.name,
            'seed': self.seed,
            'control_period': self.control_period,
            'physics_rate': self.physics_rate,
            'frame': 'world: x east, y north, z up, metres and radians',
            'robot': {
                'urdf': URDF_PATH.name, 'base_radius': BASE_RADIUS,
                'wheel_radius': WHEEL_RADIUS, 'wheel_separation': WHEEL_SEPARATION,
                'camera_height': CAMERA_HEIGHT, 'camera_hfov_deg': KINECT_HFOV,
                'max_linear': MAX_LINEAR, 'max_angular': MAX_ANGULAR,
                'start_pose': list(start),
            },
            'noise': {
                'odom_noise': self.odom_noise, 'gyro_noise': self.gyro_noise,
                'speed_noise': self.speed_noise, 'start_jitter': list(self.start_jitter),
                # per-sample standard deviations for message covariances: twist at 0.2 m/s,
                # pose figures typical of the ~22 m route's accumulated drift
                'odom_v_std': self.odom_noise * 0.2 / math.sqrt(2.0),
                'odom_w_std': self.odom_noise * 0.2 * math.sqrt(2.0) / WHEEL_SEPARATION,
                'odom_xy_std': 0.05 + 20.0 * self.odom_noise,
                'odom_yaw_std': 0.02 + 10.0 * self.odom_noise,
                'gyro_std': self.gyro_noise,
            },
            'camera': {'width': self.camera.width, 'height': self.camera.height,
                       'fx': self.camera.fx, 'fy': self.camera.fy, 'cx': self.camera.cx,
                       'cy': self.camera.cy, 'near': CAMERA_NEAR, 'far': CAMERA_FAR},
            'objects': [{'name': o['name'], 'category': o['category'],
                         'center': [round(v, 4) for v in o['center']],
                         'size': [round(v, 4) for v in o['size']]}
                        for o in self._objects],
            'layout': {k: round(v, 4) for k, v in asdict(self.layout).items()},
            'route': self._route(),
        }

    def _route(self) -> dict:
        """The route of ``describe()``: start and landmarks where this run's layout puts
        them (stop points 0.40 m before the faces)."""
        g = self._geometry(self.layout)
        return {
            'stop_distance': STOP_DISTANCE,
            'stop_distance_from': 'base centre (= camera optical centre) to the face',
            'start': [0.0, 0.0, 0.0],
            'landmarks': [
                {'name': 'open_door', 'behaviour': 'pass_through',
                 'point': [g['cross_x'], g['open_y']], 'width': DOOR_WIDTH, 'heading': 0.0},
                {'name': 'closed_door', 'behaviour': 'stop_and_turn',
                 'face': ['x', CLOSED_DOOR_FACE],
                 'stop': [CLOSED_DOOR_FACE - STOP_DISTANCE, g['closed_y']],
                 'heading': 0.0, 'turn_to': -math.pi / 2},
                {'name': 'chair', 'behaviour': 'stop_and_turn_left',
                 'face': ['y', g['chair_front']],
                 'stop': [g['chair_x'], g['chair_front'] + STOP_DISTANCE],
                 'heading': -math.pi / 2, 'turn_to': 0.0},
                {'name': 'cabinet', 'behaviour': 'stop',
                 'face': ['x', g['cabinet_front']],
                 'stop': [g['cabinet_front'] - STOP_DISTANCE, g['cabinet_y']],
                 'heading': 0.0},
            ],
        }

    @staticmethod
    def _geometry(layout: 'CorridorLayout') -> dict:
        """Positions (m, rad) of a layout's movable objects: the open door's wall x and
        centre y, the closed door's y, the chair's centre, yaw and front-most y (the face the
        route stops at), the cabinet's back x, centre y and drawer-front x."""
        sx, sy = CHAIR_SIZE[0] / 2, CHAIR_SIZE[1] / 2
        chair_y = SIDE_SOUTH + 0.02 + layout.chair_dy + sy
        yaw = layout.chair_yaw
        back = OFFICE_X[1] - layout.cabinet_dx
        return {'cross_x': CROSS_WALL_X + layout.cross_wall_dx, 'open_y': layout.open_door_y,
                'closed_y': layout.closed_door_y, 'chair_x': ROUTE_X + layout.chair_dx,
                'chair_y': chair_y, 'chair_yaw': yaw,
                'chair_front': chair_y + sy * math.cos(yaw) + sx * abs(math.sin(yaw)),
                'cabinet_back': back, 'cabinet_y': ROUTE_Y + layout.cabinet_y,
                'cabinet_front': back - CABINET_DEPTH - 0.02}

    def close(self):
        """Remove this world's bodies from the client (the client itself stays open)."""
        self._clear_scene()
        if self._robot is not None:
            remove_bodies(pb, self.client, [self._robot])
        self._robot = None

    def _clear_scene(self):
        """Remove the static bodies (everything but the robot)."""
        remove_bodies(pb, self.client, self._static_bodies)
        self._static_bodies = []
        self._objects = []
        self._category_of_body = {}
        self._name_of_body = {}

    # --- internals ---------------------------------------------------------------------------
    @staticmethod
    def _intrinsics(width: int, height: int) -> CameraIntrinsics:
        # Measured by back-projecting floor and wall pixels of known geometry: the TinyRenderer
        # puts the optical axis at column W/2 and, its rows being flipped, at row H/2 - 1.
        f = 0.5 * width / math.tan(math.radians(KINECT_HFOV) / 2.0)
        return CameraIntrinsics(width, height, f, f, width / 2.0, height / 2.0 - 1.0)

    def _configure_physics(self):
        c = self.client
        pb.setGravity(0.0, 0.0, -9.81, physicsClientId=c)
        # 20 solver iterations (pybullet's default is 50) suffice for a base on two wheels and
        # cost a third less per step
        pb.setPhysicsEngineParameter(fixedTimeStep=1.0 / self.physics_rate,
                                     numSolverIterations=SOLVER_ITERATIONS,
                                     deterministicOverlappingPairs=1, physicsClientId=c)

    def _body(self, parts, category, name, collide=True, base=(0.0, 0.0, 0.0)):
        """Static bodies from boxes, parts = [(center, half_extents, rgba), ...] in the frame
        of ``base`` = (x m, y m, yaw rad) on the floor (default: the world frame).

        pybullet takes at most 16 shapes per shape array, so longer lists become several
        bodies; they form one object of ``describe()`` (its box: the world-frame bounds).
        """
        c = self.client
        bx, by, byaw = (float(v) for v in base)
        orn = pb.getQuaternionFromEuler((0.0, 0.0, byaw))
        bodies = []
        for k in range(0, len(parts), MAX_SHAPES):
            chunk = parts[k:k + MAX_SHAPES]
            centers = [p[0] for p in chunk]
            halves = [p[1] for p in chunk]
            vis = pb.createVisualShapeArray(
                shapeTypes=[pb.GEOM_BOX] * len(chunk), halfExtents=halves,
                visualFramePositions=centers, rgbaColors=[p[2] for p in chunk],
                physicsClientId=c)
            col = -1
            if collide:
                col = pb.createCollisionShapeArray(
                    shapeTypes=[pb.GEOM_BOX] * len(chunk), halfExtents=halves,
                    collisionFramePositions=centers, physicsClientId=c)
            body = pb.createMultiBody(0.0, col, vis, [bx, by, 0.0], orn, physicsClientId=c)
            self._static_bodies.append(body)
            self._category_of_body[body] = category
            self._name_of_body[body] = name
            bodies.append(body)
        cy, sy = math.cos(byaw), math.sin(byaw)
        corners = np.array([[p[0][0] + ex * p[1][0], p[0][1] + ey * p[1][1],
                             p[0][2] + ez * p[1][2]]
                            for p in parts for ex in (-1, 1) for ey in (-1, 1) for ez in (-1, 1)])
        world = np.column_stack([bx + cy * corners[:, 0] - sy * corners[:, 1],
                                 by + sy * corners[:, 0] + cy * corners[:, 1], corners[:, 2]])
        lo, hi = world.min(axis=0), world.max(axis=0)
        self._objects.append({'name': name, 'category': category, 'bodies': bodies,
                              'center': ((lo + hi) / 2).tolist(), 'size': (hi - lo).tolist()})
        return bodies

    @staticmethod
    def _box(lo, hi, color):
        """A box part from its min and max corners."""
        lo, hi = np.asarray(lo, float), np.asarray(hi, float)
        return (((lo + hi) / 2).tolist(), ((hi - lo) / 2).tolist(), (*COLORS[color], 1.0))

    def _build_scene(self, layout: 'CorridorLayout'):
        """Build floor, walls, doors and objects where ``layout`` puts them."""
        self.layout = layout
        g = self._geometry(layout)
        cross_x, open_y = g['cross_x'], g['open_y']
        c, box, t, h = self.client, self._box, WALL_T, WALL_H
        y0, y1 = CORRIDOR_Y
        # floor: an infinite collision plane, a light slab and darker 1 m tiles on top
        # a body without a visual shape is drawn from its collision shape (a plane gets
        # pybullet's checker texture), so the collision plane carries a small visual box buried
        # below the floor tiles
        plane = pb.createCollisionShape(pb.GEOM_PLANE, physicsClientId=c)
        hidden = pb.createVisualShape(pb.GEOM_BOX, halfExtents=[0.01, 0.01, 0.01],
                                      visualFramePosition=[0.0, 0.0, -0.5], physicsClientId=c)
        floor = pb.createMultiBody(0.0, plane, hidden, [0, 0, 0], physicsClientId=c)
        pb.changeDynamics(floor, -1, lateralFriction=1.0, physicsClientId=c)
        self._static_bodies.append(floor)
        self._category_of_body[floor] = 'background'
        self._name_of_body[floor] = 'floor'
        self._floor = floor
        # (x0, y0, x1, y1, dim): the far corridor beyond the open door is unlit (dim colours)
        xd = cross_x + t / 2
        rooms = [(CORRIDOR_WEST, y0, xd, y1, ''), (xd, y0, END_WALL_X, y1, '_dim'),
                 (SIDE_X[0], SIDE_SOUTH, SIDE_X[1], y0, ''),
                 (OFFICE_X[0] - t, OFFICE_Y[0], OFFICE_X[1], OFFICE_Y[1], '')]
        # the floor is drawn as TILE m squares
        tiles = []
        for x0, ya, x1, yb, dim in rooms:
            for i in range(math.floor(x0 / TILE), math.ceil(x1 / TILE)):
                for j in range(math.floor(ya / TILE), math.ceil(yb / TILE)):
                    lo = (max(i * TILE, x0), max(j * TILE, ya), -0.01)
                    hi = (min((i + 1) * TILE, x1), min((j + 1) * TILE, yb), 0.0)
                    if hi[0] - lo[0] > 0.01 and hi[1] - lo[1] > 0.01:
                        light = (i + j) % 2
                        tiles.append(box(lo, hi, ('floor' if light else 'floor_tile') + dim))
        self._body(tiles, 'background', 'floor_tiles', collide=False)
        self._body([box((CORRIDOR_WEST - t, OFFICE_Y[0] - t, h),
                        (OFFICE_X[1] + t, y1 + t, h + 0.05), 'ceiling'),
                    box((xd, y0, h - 0.01), (END_WALL_X, y1, h), 'ceiling_dim')],
                   'background', 'ceiling', collide=False)
        # walls
        dh = DOOR_WIDTH / 2 + 0.05          # half width of the wall opening (frame included)
        oy0, oy1 = ROUTE_Y - OFFICE_DOOR_WIDTH / 2, ROUTE_Y + OFFICE_DOOR_WIDTH / 2
        walls = [
            box((CORRIDOR_WEST - t, y1, 0), (xd, y1 + t, h), 'wall'),                # north
            box((xd, y1, 0), (END_WALL_X + t, y1 + t, h), 'wall_dim'),
            box((CORRIDOR_WEST - t, y0 - t, 0), (xd, y0, h), 'wall'),                # south
            box((xd, y0 - t, 0), (SIDE_X[0], y0, h), 'wall_dim'),
            box((CORRIDOR_WEST - t, y0 - t, 0), (CORRIDOR_WEST, y1 + t, h), 'wall'),  # west
            # cross wall with the open door's opening
            box((cross_x - t / 2, y0, 0), (cross_x + t / 2, open_y - dh, h), 'wall'),
            box((cross_x - t / 2, open_y + dh, 0), (cross_x + t / 2, y1, h), 'wall'),
            box((cross_x - t / 2, open_y - dh, DOOR_HEIGHT + 0.06),
                (cross_x + t / 2, open_y + dh, h), 'wall'),
            # side corridor
            box((SIDE_X[0] - t, SIDE_SOUTH - t, 0), (SIDE_X[0], y0, h), 'wall'),     # west
            box((SIDE_X[0] - t, SIDE_SOUTH - t, 0), (SIDE_X[1], SIDE_SOUTH, h), 'wall'),
            # end wall of corridor 2 = east wall of the side corridor = office west wall,
            # with the office doorway
            box((END_WALL_X, y0, 0), (END_WALL_X + t, y1 + t, h), 'wall_dim'),
            box((END_WALL_X, oy1, 0), (END_WALL_X + t, y0, h), 'wall'),
            box((END_WALL_X, OFFICE_Y[0] - t, 0), (END_WALL_X + t, oy0, h), 'wall'),
            box((END_WALL_X, oy0, DOOR_HEIGHT + 0.06), (END_WALL_X + t, oy1, h), 'wall'),
            # office
            box((END_WALL_X, OFFICE_Y[1], 0), (OFFICE_X[1] + t, OFFICE_Y[1] + t, h), 'wall'),
            box((END_WALL_X, OFFICE_Y[0] - t, 0), (OFFICE_X[1] + t, OFFICE_Y[0], h), 'wall'),
            box((OFFICE_X[1], OFFICE_Y[0] - t, 0), (OFFICE_X[1] + t, OFFICE_Y[1] + t, h),
                'wall'),
        ]
        self._body(walls, 'background', 'walls')
        # the start door, beside the start in the north wall
        self._closed_door('start_door', axis='y', face=y1 - 0.03, center=0.0, outward=-1.0)
        # the open door: frame and leaf swung open into the dim far corridor
        xa, xb = cross_x - t / 2 - 0.02, cross_x + t / 2 + 0.02
        half = DOOR_WIDTH / 2
        frame = [box((xa, open_y + half, 0), (xb, open_y + dh, DOOR_HEIGHT + 0.06),
                     'open_frame'),
                 box((xa, open_y - dh, 0), (xb, open_y - half, DOOR_HEIGHT + 0.06),
                     'open_frame'),
                 box((xa, open_y - dh, DOOR_HEIGHT), (xb, open_y + dh, DOOR_HEIGHT + 0.06),
                     'open_frame'),
                 box((xb, open_y + half - 0.04, 0.01),
                     (xb + DOOR_WIDTH - 0.05, open_y + half, DOOR_HEIGHT - 0.01), 'open_leaf')]
        self._body(frame, 'open_door', 'open_door')
        # the closed door at the end of the corridor
        self._closed_door('closed_door', axis='x', face=CLOSED_DOOR_FACE,
                          center=g['closed_y'], outward=-1.0)
        # the chair at the end of the side corridor, facing north (built about its centre)
        sx, sy = CHAIR_SIZE[0] / 2, CHAIR_SIZE[1] / 2
        chair = [box((-sx, -sy, 0.40), (sx, sy, 0.48), 'chair_red'),                 # seat
                 box((-sx, -sy, 0.48), (sx, -sy + 0.06, 1.00), 'chair_red')]         # back
        for lx in (-sx, sx - 0.035):
            for ly in (-sy, sy - 0.035):
                chair.append(box((lx, ly, 0.0), (lx + 0.035, ly + 0.035, 0.40), 'chair_legs'))
        self._body(chair, 'chair', 'chair', base=(g['chair_x'], g['chair_y'], g['chair_yaw']))
        # the cabinet against (or off) the office's east wall, facing west
        xf, front, cy = g['cabinet_back'], g['cabinet_front'], g['cabinet_y']
        xb_ = xf - CABINET_DEPTH
        wy = CABINET_WIDTH / 2
        cab = [box((xb_, cy - wy, 0.0), (xf, cy + wy, CABINET_HEIGHT), 'cabinet')]
        for k in range(4):
            z0 = 0.06 + k * 0.385
            cab.append(box((front, cy - wy + 0.04, z0), (xb_, cy + wy - 0.04, z0 + 0.35),
                           'drawer'))
            cab.append(box((front - 0.025, cy - 0.12, z0 + 0.27), (front, cy + 0.12, z0 + 0.30),
                           'drawer_handle'))
        self._body(cab, 'cabinet', 'cabinet')

    def _closed_door(self, name, axis, face, center, outward):
        """A brown door panel with casing and handle whose surface is at ``face``.

        axis: 'x' for a door in a wall of constant x, 'y' likewise; outward: the sign of the
        direction the door faces (towards the robot's side).
        """
        box, half = self._box, DOOR_WIDTH / 2

        def part(u0, u1, n0, n1, z0, z1, color):
            # u along the wall, n along the wall normal
            if axis == 'x':
                return box((n0, u0, z0), (n1, u1, z1), color)
            return box((u0, n0, z0), (u1, n1, z1), color)

        back = face - outward * 0.03
        n0, n1 = sorted((face, back))
        c0, c1 = sorted((face - outward * 0.01, back))
        h0, h1 = sorted((face, face + outward * 0.05))
        hu = center - outward * (half - 0.10) * (1 if axis == 'x' else -1)
        parts = [part(center - half, center + half, n0, n1, 0.0, DOOR_HEIGHT, 'door_panel'),
                 part(center - half - 0.06, center - half, c0, c1, 0.0, DOOR_HEIGHT + 0.06,
                      'door_casing'),
                 part(center + half, center + half + 0.06, c0, c1, 0.0, DOOR_HEIGHT + 0.06,
                      'door_casing'),
                 part(center - half, center + half, c0, c1, DOOR_HEIGHT, DOOR_HEIGHT + 0.06,
                      'door_casing'),
                 part(hu - 0.06, hu + 0.06, h0, h1, 0.98, 1.02, 'door_handle')]
        self._body(parts, 'closed_door', name)

    def _load_robot(self, start):
        c = self.client
        if self._robot is not None:
            pb.removeBody(self._robot, physicsClientId=c)
        orn = pb.getQuaternionFromEuler((0.0, 0.0, start[2]))
        with quiet_stdout():
            # implicit cylinders: exact wheel radius (the default mesh is 2.5 % larger)
            flags = pb.URDF_USE_INERTIA_FROM_FILE | pb.URDF_USE_IMPLICIT_CYLINDER
            robot = pb.loadURDF(str(URDF_PATH), [start[0], start[1], 0.001], orn, flags=flags,
                                physicsClientId=c)
        self._robot = robot
        names = {pb.getJointInfo(robot, j, physicsClientId=c)[1].decode(): j
                 for j in range(pb.getNumJoints(robot, physicsClientId=c))}
        self._wheels = [names['wheel_left_joint'], names['wheel_right_joint']]
        self._camera_link = names['camera_joint']
        # casters and body slide without friction; the wheels grip
        pb.changeDynamics(robot, -1, lateralFriction=0.0, spinningFriction=0.0,
                          rollingFriction=0.0, physicsClientId=c)
        for j in self._wheels:
            pb.changeDynamics(robot, j, lateralFriction=1.0, spinningFriction=0.0,
                              rollingFriction=0.0, physicsClientId=c)
        # settle on the floor with the wheels held
        self._set_wheels(0.0, 0.0)
        for _ in range(24):
            pb.stepSimulation(physicsClientId=c)

    def _set_wheels(self, linear, angular, gains=(1.0, 1.0)):
        """Differential-drive inverse kinematics to wheel velocity motors (rad/s)."""
        half = 0.5 * WHEEL_SEPARATION
        targets = [(linear - angular * half) / WHEEL_RADIUS * gains[0],
                   (linear + angular * half) / WHEEL_RADIUS * gains[1]]
        pb.setJointMotorControlArray(self._robot, self._wheels, pb.VELOCITY_CONTROL,
                                     targetVelocities=targets, forces=[WHEEL_TORQUE] * 2,
                                     physicsClientId=self.client)

    def _check_contacts(self):
        """Record the start of every contact of the robot with anything but the floor."""
        touching = {cp[2] for cp in pb.getContactPoints(bodyA=self._robot,
                                                         physicsClientId=self.client)}
        touching -= {self._floor, self._robot}
        for body in sorted(touching - self._touching):
            name = self._name_of_body.get(body, str(body))
            self.collisions.append((self._steps / self.physics_rate, name))
        self._touching = touching

    def _camera_frame(self):
        state = pb.getLinkState(self._robot, self._camera_link, computeForwardKinematics=True,
                                physicsClientId=self.client)
        pos, orn = state[4], state[5]
        rot = np.array(pb.getMatrixFromQuaternion(orn)).reshape(3, 3)
        return np.asarray(pos), rot[:, 0], rot[:, 2]

    def _projection(self, width, height, roi=1.0):
        tan_h = roi * math.tan(math.radians(KINECT_HFOV) / 2.0)
        tan_v = tan_h * height / width
        vfov = math.degrees(2.0 * math.atan(tan_v))
        return pb.computeProjectionMatrixFOV(vfov, width / height, CAMERA_NEAR, CAMERA_FAR)

    def _view(self, eye, forward, up):
        return pb.computeViewMatrix(eye.tolist(), (eye + forward).tolist(), up.tolist())

    def _render(self, eye, forward, up):
        w, h = self.camera.width, self.camera.height
        _, _, rgba, buf, _ = pb.getCameraImage(
            w, h, self._view(eye, forward, up), self._projection(w, h),
            renderer=pb.ER_TINY_RENDERER, flags=pb.ER_NO_SEGMENTATION_MASK,
            physicsClientId=self.client)
        rgba = np.asarray(rgba, dtype=np.uint8).reshape(h, w, 4)
        color = np.ascontiguousarray(rgba[:, :, :3])
        depth = depth_buffer_to_metric(np.asarray(buf).reshape(h, w), CAMERA_NEAR, CAMERA_FAR)
        return color, depth

    def _category(self, eye, forward, up):
        """Object category dominating the central region of the image.

        A segmentation render of the central CATEGORY_ROI of the view (CATEGORY_RES pixels) is
        counted per category; pixels whose line of sight passes through the open doorway count
        for the open door (the camera sees the door's opening, whatever lies beyond it).  The
        category with the most pixels wins if it covers CATEGORY_MIN_SHARE of the region,
        otherwise the camera sees 'background'.
        """
        w, h = CATEGORY_RES
        _, _, _, buf, seg = pb.getCameraImage(
            w, h, self._view(eye, forward, up), self._projection(w, h, CATEGORY_ROI),
            renderer=pb.ER_TINY_RENDERER, physicsClientId=self.client)
        seg = np.asarray(seg).reshape(h, w)
        z = depth_buffer_to_metric(np.asarray(buf).reshape(h, w), CAMERA_NEAR, CAMERA_FAR)
        labels = np.full((h, w), 'background', dtype=object)
        for body in np.unique(seg[seg >= 0]):
            labels[seg == body] = self._category_of_body.get(int(body), 'background')
        # rays through the doorway: pixel (u, v) looks along forward + a right - b up
        f = 0.5 * w / (CATEGORY_ROI * math.tan(math.radians(KINECT_HFOV) / 2.0))
        a = (np.arange(w) - w / 2.0) / f
        b = (np.arange(h) - (h / 2.0 - 1.0)) / f
        right = -np.cross(up, forward)
        d = (forward[None, None, :] + a[None, :, None] * right[None, None, :]
             - b[:, None, None] * up[None, None, :])
        with np.errstate(divide='ignore', invalid='ignore'):
            door_x, door_y = CROSS_WALL_X + self.layout.cross_wall_dx, self.layout.open_door_y
            s = (door_x - eye[0]) / d[:, :, 0]
            p = eye[None, None, :] + s[:, :, None] * d
            through = ((s > 0) & (s < z) & (np.abs(p[:, :, 1] - door_y) < DOOR_WIDTH / 2)
                       & (p[:, :, 2] > 0.0) & (p[:, :, 2] < DOOR_HEIGHT))
        labels[through] = 'open_door'
        names, counts = np.unique(labels[labels != 'background'].astype(str),
                                  return_counts=True)
        if names.size == 0:
            return 'background'
        best = int(np.argmax(counts))
        return str(names[best]) if counts[best] >= CATEGORY_MIN_SHARE * seg.size else 'background'
