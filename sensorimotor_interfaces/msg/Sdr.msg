# Sdr.msg: a sparse distributed representation, as the indices of its active bits
std_msgs/Header header      # stamp of the observation the SDR encodes
uint32 width                # number of bits of the SDR (e.g. 1024)
uint32[] active             # active bit indices, sorted ascending, each < width, no repeats
