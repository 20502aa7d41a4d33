# DockingState.msg: ground truth of one docking step from the sim bridge (never for control)
uint8 OUTCOME_NONE=0                    # the trial goes on, or the trial manager judges it from the flags
uint8 OUTCOME_DOCKED=1                  # grasp executed in the stopping area with the goblet reached
uint8 OUTCOME_GRASP_MISSED=2            # grasp executed elsewhere
uint8 OUTCOME_COLLISION=3               # the robot touched the shelf
uint8 OUTCOME_TIME_LIMIT=4              # the trial's time ran out

std_msgs/Header header                  # stamp of the step on the sim clock; frame_id = 'world' (landmark frame)
builtin_interfaces/Time trial_start     # sim time of this trial's start (trial time = stamp - trial_start)
float64 time                            # s since the trial's start
bool has_image                          # a camera frame was delivered at this step
builtin_interfaces/Time image_stamp     # capture time of that frame (sim clock; zero when none)
float64 image_time                      # s since the trial's start of that capture (NaN when none)
bool in_stopping_area                   # both foot centres in the 220 x 130 mm stopping area
bool grasp_reached                      # the goblet is within grasp distance and yaw tolerance
bool grasp_executed                     # a grasp step was executed
bool halted                             # the robot did not move this step
bool collision                          # the robot touched the shelf
geometry_msgs/Pose2D pose               # torso pose: x m, y m, theta rad (yaw), landmark frame
geometry_msgs/Pose2D left_foot          # foot centre pose, m and rad (NaN when unknown)
geometry_msgs/Pose2D right_foot         # foot centre pose, m and rad (NaN when unknown)
bool landmark_in_frame                  # landmark_px holds the frame's landmark points
float64[] landmark_px                   # 4 landmark points as column, row pairs (8 values), px; NaN behind the camera
WalkCommand applied                     # command the world took this step (after its limits)
WalkCommand acting                      # command acting on the robot this step (after the command delay)
string[] adjusted                       # what the world changed in the command (wrapped or clamped), one sentence each
float64 command_delay                   # s between a command's arrival and its effect
uint8 outcome                           # OUTCOME_*: set on a trial's last step by whoever ends it (demonstrations); the bridge sends OUTCOME_NONE
