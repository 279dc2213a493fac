# Speed step 0 -> 2 rad/s of one drive motor under PID, EERL, FPRRL and IFPRRL (Section IV-A,
# Figs. 9-11). The setpoint is a raw step (x1d' = x1d'' = 0), as in the paper.
/**:
  ros__parameters:
    # The paper's speed-loop figures come from a fine simulation step: its FPRRL/IFPRRL chatter
    # of +-0.003 V is what 0.1 ms gives (the product's 1 ms gives +-0.011 V; README).
    motor_rate: 10000.0
    kinematic_rate: 1000.0
mower_sim:
  ros__parameters:
    kind: motor
    duration: 3.0
    controllers: PID,EERL,FPRRL,IFPRRL
    setpoint: 2.0
    jitter_start: 2.0        # s: steady window of the jitter
    jitter_end: 3.0
left_motor_controller:
  ros__parameters:
    setpoint_filter_bandwidth: 0.0
