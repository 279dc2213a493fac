# The same step with the disturbance (42): d = 100 rad/s^3 from t = 2.5 s (Section IV-B,
# Figs. 12-13). Recovery is measured from 2.5 s in a band of 0.01 rad/s.
/**:
  ros__parameters:
    # The paper's speed-loop figures come from a fine simulation step: its FPRRL/IFPRRL chatter
    # of +-0.003 V is what 0.1 ms gives (the product's 1 ms gives +-0.011 V; README).
    motor_rate: 10000.0
    kinematic_rate: 1000.0
mower_sim:
  ros__parameters:
    kind: motor
    duration: 5.0
    controllers: PID,EERL,FPRRL,IFPRRL
    setpoint: 2.0
    recovery_band: 0.01
    jitter_start: 1.5
    jitter_end: 2.49         # s: the 10 ms average must not reach the step at 2.5 s
left_motor_controller:
  ros__parameters:
    setpoint_filter_bandwidth: 0.0
sim_plant:
  ros__parameters:
    disturbance:
      step_time: 2.5
      step_amplitude: 100.0
