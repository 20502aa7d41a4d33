# MuscleCommand.msg: setpoints for some of the arm's muscle units; units not named keep their
# mode and setpoint, and an empty command means "hold" (it still answers a lockstep step)
uint8 POSITION=0            # control_mode: setpoint is a motor position, m
uint8 FORCE=1               # control_mode: setpoint is a tendon force, N

std_msgs/Header header      # stamp = stamp of the observation this command answers
string[] name               # muscle unit names, e.g. 'biceps_longus'
uint8[] control_mode        # POSITION or FORCE, per named unit
float64[] setpoint          # m for POSITION, N for FORCE; a non-finite value: that unit holds
