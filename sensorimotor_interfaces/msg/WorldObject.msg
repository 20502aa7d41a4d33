# WorldObject.msg: one static object of a simulated world
string name                 # object name, e.g. 'closed_door'
string category             # image category it shows, e.g. 'cabinet'
geometry_msgs/Point center  # centre of its bounding box, m, world frame
geometry_msgs/Vector3 size  # bounding box size along x, y, z, m
