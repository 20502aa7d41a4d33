# ArmPrediction.msg: multi-step predictions of one field by the arm HTM node, made at one observation (time t)
std_msgs/Header header      # stamp of the observation the predictions were made at (t)
string field                # predicted field, e.g. 'elbow' (joint angle, rad) or 'biceps_longus.motor_position' (m)
float64 period              # seconds per step (0.02 at 50 Hz)
uint32[] steps              # horizons k in steps, ascending (e.g. 1..10)
float64[] value             # raw prediction for target time t + k*period, in the field's unit; NaN = none yet
float64[] mean3             # eq. (1): mean of the k-step predictions made at t-2, t-1 and t (for target t + k*period)
float64[] median5           # eq. (2): median of the k-step predictions made at t-4 .. t, the filtered value for target t + (k - median5_delay_steps)*period
int32 median5_delay_steps   # 2: eq. (2) needs predictions made two steps after the raw one
float64 anomaly             # raw anomaly of step t (fraction of active columns not predicted)
bool learning               # the model learned at step t
bool recall                 # the node was recalling (commanding the muscles from its predictions) at t
