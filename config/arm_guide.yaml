# arm_guide defaults (arm_guide --ros-args --params-file THIS).
# Checked against the node's declarations by test/unit/test_params_yaml.py.
arm_guide:
  ros__parameters:
    use_sim_time: true           # the bridge owns /clock
    scenario: handshake          # handshake | lifts | stimulus_lifts | sine_setpoint
    seed: 0                      # variations of the person
    teach_until: -1.0            # s; stimulus_lifts: test from here (120); sine: biceps until here (100); < 0 = those
    stimulus_strength: 1.0       # teaching knob turns (1 = 1.2 rad)
    test_strengths: [1.0, 0.5, 1.0]   # stimulus_lifts: the test phase's knob turns
    duration: 0.0                # s; 0 = the scenario's
    exit_when_finished: false    # true: exit after answering the end
    wait_for_command_subscribers: 0   # hold the first answer until /sim/arm/guidance has N readers
