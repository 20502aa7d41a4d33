"""Hierarchical Temporal Memory core: SDRs, encoders, spatial pooler, temporal memory,
multi-step predictor, anomaly likelihood and persistence.  numpy + numba only, no ROS."""
