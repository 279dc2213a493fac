# The calibration run (mower-launch --scenario calibrate --no-plant --record BAG): the motor
# controllers are replaced by motor_exciter, which drives both wheels open loop through their
# voltage topics, with the robot lifted (wheels free). mower-calibrate BAG identifies a, b, c
# of (18) for each wheel from the recorded voltages and encoder speeds.
mower_sim:
  ros__parameters:
    kind: calibrate
    duration: 0.0            # the whole sequence (about 13 s) and 1 s more
motor_exciter:
  ros__parameters:
    step_voltage: 12.0       # V: steps up and down, 2.5 s each (the mechanical pole, 0.6 s)
    step_time: 2.5
    rest: 0.5
    prbs_voltage: 8.0        # V: a random sequence of 20 ms bits (the electrical pole, 10 ms)
    prbs_bit_time: 0.02
    prbs_time: 6.0
    seed: 7
    voltage_limit: 24.0
