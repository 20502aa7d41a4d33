# DockingEstimate.msg: what the docking node perceived, predicted and commanded for one frame
uint8 STOP_NONE=0           # walking (or bridging a lost landmark with predictions)
uint8 STOP_NOT_SEEN=1       # landmark not seen
uint8 STOP_NAN=2            # a non-finite percept, prediction or command
uint8 STOP_GRASP=3          # grasp reached: halting grasp step
uint8 STOP_NO_PREDICTION=4  # predictive mode without a prediction yet
uint8 STOP_BAD_FRAME=5      # frame of the wrong size or encoding, or malformed
uint8 STOP_ERROR=6          # the agent failed on this frame
uint8 STOP_AWAITING_TRIAL=7 # a frame of the old trial after ~/reset (await_trial_start)

std_msgs/Header header              # stamp = capture time of the frame answered; frame_id = the camera frame
uint32 trial                        # trials begun by the node since it started
string mode                         # agent mode: 'reactive' or 'predictive'
bool learning                       # trial learning (CACLA) on
bool seen                           # the landmark was found in the frame
LandmarkIdentities percept          # identities of this frame (NaN when not seen)
LandmarkIdentities predicted        # Elman prediction used for the command (NaN when none)
WalkCommand command                 # the command sent on cmd_vel (and grasp)
uint8 stop_reason                   # STOP_* constant
bool grasp_held                     # a grasp was sent and is held until the trial ends
float64 grasp_probability           # CACLA grasp output, 0 .. 1 (NaN when not evaluated)
float64 step_time                   # s the node spent on this frame
