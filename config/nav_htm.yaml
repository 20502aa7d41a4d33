# nav_htm (nav_htm/nav_htm_node.py): Nav-HTM prediction of the next motion command
nav_htm:
  ros__parameters:
    use_sim_time: true
    model_dir: ''                     # folder written by nav_htm_train (required)
    save_dir: ''                      # ~/save_model target; empty = model_dir
    closed_loop: false                # true: drive /cmd_vel, feed predictions back
    learn: false                      # online learning (also ~/set_learning)
    p_threshold: 0.9                  # anomaly likelihood of action retrieval (P_th)
    impulse_step: 0                   # 1-based prediction that gets the impulse; 0 = none
    impulse_amplitude: 15.0           # cm/s on the predicted translational speed
    warm_up: true                     # compile kernels on a copy before the first sample
    stage_log: ''                     # per-step stage times file (JSON lines); '' = none
    autostart: true                   # false: wait unconfigured for lifecycle transitions
