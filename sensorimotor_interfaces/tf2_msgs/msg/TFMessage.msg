# TFMessage.msg: a set of transforms, as /tf (moving frames) and /tf_static (fixed frames) carry
geometry_msgs/TransformStamped[] transforms   # each: header (stamp, parent frame), child_frame_id, translation m, rotation quaternion
