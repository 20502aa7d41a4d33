# MuscleStates.msg: proprioception of the tendon-driven arm's muscle units, one entry per unit
uint8 POSITION=0            # control_mode: the ganglion PID holds a motor position setpoint (m)
uint8 FORCE=1               # control_mode: the ganglion PID holds a tendon force setpoint (N)

std_msgs/Header header      # stamp of the observation
string[] name               # muscle unit names, e.g. 'biceps_longus'
float64[] motor_position    # tendon length wound in by the motor, m (+ = contraction)
float64[] motor_velocity    # d(motor_position)/dt, m/s
float64[] spring_elongation # series-elastic spring elongation, m
float64[] force             # tendon force, N (>= 0: a tendon only pulls)
float64[] setpoint          # the unit's current setpoint: m in POSITION mode, N in FORCE mode
uint8[] control_mode        # POSITION or FORCE, per unit
