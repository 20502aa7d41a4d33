# ArmGuidance.msg: what the person does at one step: the hand on the wrist and the knob
std_msgs/Header header              # stamp = stamp of the observation this guidance answers
bool hand_active                    # the hand pulls the wrist toward hand_target
geometry_msgs/Point hand_target     # hand target of the wrist, m, world frame
float64 knob_command                # angle the person turns the stimulus knob to, rad
