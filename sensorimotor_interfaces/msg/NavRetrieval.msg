# NavRetrieval.msg: a Nav-HTM prediction above P_th replaced by the remembered action
std_msgs/Header header      # stamp of the record (observation) of the step
uint32 step                 # the node's step (as in NavAnomaly)
float64 likelihood          # anomaly likelihood that triggered the retrieval, 0 .. 1
float64 p_threshold         # P_th in force, 0 .. 1
float64 linear              # command predicted after the retrieval, m/s
float64 angular             # rad/s
int64 retrieved_from        # demonstration sample index of the memory entry used (-1 unknown)
