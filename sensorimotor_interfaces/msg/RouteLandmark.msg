# RouteLandmark.msg: one landmark of the route a demonstration follows (corridor world)
string name                 # e.g. 'open_door', 'closed_door', 'chair', 'cabinet'
string behaviour            # what the demonstrator does there, e.g. 'pass_through', 'stop_and_turn'
geometry_msgs/Point point   # pass-through point, m, world (NaN when none)
float64 width               # opening width, m (NaN when none)
float64 heading             # heading of the approach, rad
string face_axis            # axis the landmark's face is normal to: 'x', 'y' or '' (none)
float64 face                # coordinate of the face along face_axis, m (NaN when none)
geometry_msgs/Point stop    # where the robot stops, m, world (NaN when none)
float64 turn_to             # heading turned to after the stop, rad (NaN = no turn)
