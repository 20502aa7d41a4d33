# NavAnomaly.msg: the Nav-HTM node's anomaly figures and command of one step
std_msgs/Header header      # stamp of the record (observation) the step took
uint32 step                 # steps of the node since it started (1 = first)
float64 raw_anomaly         # TM raw anomaly, fraction of active columns not predicted (NaN none)
float64 likelihood          # anomaly likelihood of the input record, 0 .. 1 (NaN none)
float64 log_likelihood      # log-scaled anomaly likelihood (NaN none)
bool retrieved              # the input action was replaced by the remembered one (likelihood > P_th)
bool impulse                # the impulse was added to this step's prediction
uint8 category              # image category of the record (ImageCategory CATEGORY_*)
float64 min_depth           # ROI minimum depth of the record, m (NaN missing)
float64 sent_linear         # motion input sent to the model, m/s (the fed-back command in closed loop)
float64 sent_angular        # rad/s
float64 input_linear        # motion the TM received, m/s (the remembered one when retrieved)
float64 input_angular       # rad/s
float64 linear              # predicted next command, m/s
float64 angular             # predicted next command, rad/s
