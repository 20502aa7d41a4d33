# WorldInfo.msg: the world the sim bridge runs and the bridge's settings (latched, again at each reset)
string MODE_LOCKSTEP=lockstep # sim time advances one control period per answered observation
string MODE_REALTIME=realtime # wall-clock pacing

std_msgs/Header header                  # stamp = sim time of the current trial's start; frame_id = the world frame
string world                            # registered world name, e.g. 'corridor', 'docking'
int64 seed                              # seed the bridge started with
int64 trial_seed                        # seed of the current trial (= seed before any reset)
uint32 resets                           # trial resets so far (0 = first trial)
string mode                             # MODE_LOCKSTEP or MODE_REALTIME
float64 control_period                  # s per step
float64 physics_rate                    # Hz of the physics step (NaN when not given)
uint32 image_width                      # px of the camera the bridge renders
uint32 image_height                     # px
geometry_msgs/Pose2D start_pose         # robot start of this trial: x m, y m, theta rad, world frame (NaN: none)
WorldObject[] objects                   # static objects of the world
RouteLandmark[] route                   # landmarks of the demonstrated route (empty: none)
diagnostic_msgs/KeyValue[] figures      # every other figure of the world's description: key = dotted path (list items by index), value = the number, true/false, null or text
