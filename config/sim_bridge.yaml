# sim_bridge defaults (ros2 run sensorimotor_prediction sim_bridge --ros-args --params-file THIS).
# Checked against the node's declarations by test/unit/test_params_yaml.py.
sim_bridge:
  ros__parameters:
    world: corridor              # a name from sim_bridge/worlds/__init__.py
    mode: realtime               # realtime | lockstep
    seed: 0
    gui: false                   # true opens the pybullet GUI (needs a display)
    image_width: 160             # px, up to 640
    image_height: 120            # px, up to 480
    camera_rate: 10.0            # Hz, realtime
    odom_rate: 30.0              # Hz, realtime physics tick (odometry, imu, clock, pose)
    control_period: 0.0          # s per lockstep step; 0 = the world's (corridor: 1 s)
    command_timeout: 1.5         # s, realtime: then the robot stops
    lockstep_timeout: 5.0        # wall s, lockstep: then the last command is kept
    max_steps: 0                 # 0 = unlimited
    duration: 0.0                # sim s, 0 = unlimited
    wait_for_command_publishers: 1  # lockstep: first observation once a commander is there
    wait_for_subscribers: 0      # lockstep: ... and this many readers of each observed stream
    discovery_timeout: 30.0      # wall s
    latency: none                # docking only: none | lan | wifi (paper Table 1)
    camera_share: 0.5            # docking only: share of each cycle latency on the camera
    command_share: -1.0          # docking only: share on the commands; negative = 1 - camera_share
    start_jitter: 0.03           # corridor only: std of the start position, m (cut at 3 std)
    start_yaw_jitter: 2.0        # corridor only: std of the start heading, deg
    layout_jitter: 0.0           # corridor only: objects up to this far from nominal, m (per seed)
    chair_turn: 20.0             # corridor only: with layout_jitter, the chair turned up to this, deg
    arm_noise: 1.0               # arm only: sensor noise scale (1 = the real arm's, 0 = exact)
