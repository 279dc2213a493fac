# Profile "paper": the controller as printed (with the misprints of docs/paper_notes.md corrected):
# the printed gains, sgn(s3), no voltage, speed or wheel limits, ideal measurement of the
# wheel acceleration. Used to reproduce the paper's figures. On the tracking scenarios it
# needs physically impossible commands; mower-sim reports them (peak_command_voltage_V).
/**:
  ros__parameters:
    use_sim_time: true
    wheel_radius: 0.1
    track_width: 0.3
    motor_rate: 1000.0
    kinematic_rate: 100.0

kinematic_controller:
  ros__parameters:
    x_speed_gain: 3.0        # a1, Section IV-C
    x_error_gain: 10.0       # b1
    y_speed_gain: 3.0        # a2
    y_error_gain: 10.0       # b2
    heading_gain: 3.0        # k3 (printed "a3 = 3.0", docs/paper_notes.md M11)
    heading_switch_gain: 0.5 # eta3 (printed "b3 = 0.5")
    heading_switch: sign
    differentiator_bandwidth: 100.0
    differentiator_start: zero      # xi(0) = 0 as printed
    differentiator_discretisation: exact  # the paper's simulation is continuous-time
    heading_hold_speed: 0.0
    heading_gating: false
    max_linear_speed: 0.0
    max_angular_speed: 0.0
    max_wheel_speed: 0.0

left_motor_controller:
  ros__parameters:
    control_law: IFPRRL
    surface_gain: 10.0
    eso_bandwidth: 60.0
    acceleration_source: plant    # the paper's figures behave as if x2 were measured
    voltage_limit: 0.0            # no clamp
    # Without (x1d', x1d'') the cascade limit-cycles; a filter faster than the heading
    # differentiator supplies them (docs/paper_notes.md D1). No rate bound.
    setpoint_hold: zero           # the staircase as it comes
    setpoint_filter_order: 2
    setpoint_filter_bandwidth: 300.0
    setpoint_rate_limit: 0.0
    model: {resistance: 2.0, inductance: 0.02, inertia: 10.1, emf_constant: 1.8,
            torque_constant: 17.2, damping: 1.19}
    fprrl: {k: 10.0, rho: 0.1, sigma: 0.01, varpi: 0.3, epsilon: 1.0}
    eerl: {k: 0.2, delta: 0.1, alpha: 20.0, p: 10.0, varpi: 0.3, epsilon: 10.0}
    pid: {kp: 8.0, ki: 30.0, kd: 0.0}

right_motor_controller:
  ros__parameters:
    control_law: IFPRRL
    surface_gain: 10.0
    eso_bandwidth: 60.0
    acceleration_source: plant
    voltage_limit: 0.0
    setpoint_hold: zero           # the staircase as it comes
    setpoint_filter_order: 2
    setpoint_filter_bandwidth: 300.0
    setpoint_rate_limit: 0.0
    model: {resistance: 2.0, inductance: 0.02, inertia: 10.1, emf_constant: 1.8,
            torque_constant: 17.2, damping: 1.19}
    fprrl: {k: 10.0, rho: 0.1, sigma: 0.01, varpi: 0.3, epsilon: 1.0}
    eerl: {k: 0.2, delta: 0.1, alpha: 20.0, p: 10.0, varpi: 0.3, epsilon: 10.0}
    pid: {kp: 8.0, ki: 30.0, kd: 0.0}

trajectory_publisher:
  ros__parameters:
    detour:
      max_acceleration: 0.0  # the reference speed steps at the junctions, as printed
      transition_length: 0.0 # and so does the curvature: half circles joined to the stripes

sim_plant:
  ros__parameters:
    left_motor: {resistance: 2.0, inductance: 0.02, inertia: 10.1, emf_constant: 1.8,
                 torque_constant: 17.2, damping: 1.19}
    right_motor: {resistance: 2.0, inductance: 0.02, inertia: 10.1, emf_constant: 1.8,
                  torque_constant: 17.2, damping: 1.19}
    substeps: 1
