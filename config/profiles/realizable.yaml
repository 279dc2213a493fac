# Profile "realizable" (the default): the paper's controller on a robot that has a 24 V
# battery, within the speeds a mower of this size drives. Every value that differs from the
# paper is justified here; the numbers it reaches are in README.md ("Reproduction").
/**:
  ros__parameters:
    use_sim_time: true
    wheel_radius: 0.1        # m, Section IV-C
    track_width: 0.3         # m, Section IV-C ("distance between the two wheels")
    motor_rate: 1000.0       # Hz, motor loop and encoders (the 1 ms control period)
    kinematic_rate: 100.0    # Hz, positioning system and kinematic loop

kinematic_controller:
  ros__parameters:
    # Position law (28)/(29). The printed a1 = a2 = 3 m/s asks for |(u1, u2)| ~ 4 m/s, eight
    # times v_max: the curvature-keeping limiter then scales the yaw rate down with the speed
    # and the robot cannot turn onto the path. With a1, a2 about v_max the law asks for what
    # the body can do. a1 > a2 closes the larger initial x error (the detour starts 1 m
    # ahead of its reference) faster; b = 8 1/m keeps the outer rates a*b = 3.6 and 2.8 1/s
    # below the attitude loop's (k3 + eta3/phi = 36 1/s), the paper's own inner-faster rule.
    # Chosen from a grid of a1, a2 in {0.35, 0.45, 0.55} x b1, b2 in {3 ... 15} on the circle
    # and the detour; the neighbours of this point also meet every band.
    x_speed_gain: 0.45       # a1, m/s
    x_error_gain: 8.0        # b1, 1/m
    y_speed_gain: 0.35       # a2, m/s
    y_error_gain: 8.0        # b2, 1/m
    heading_gain: 3.0        # k3, 1/s: printed
    heading_switch_gain: 0.5 # eta3, rad/s: printed
    # sgn(s3) puts a +-0.5 rad/s square wave on the wheels (kilovolts of chatter through the
    # setpoint feed-forward); a boundary layer of 0.015 rad keeps eta3 inside it as a gain of
    # 33 1/s. 0.01 rad chatters on the 0.01 m/s arcs, 0.02 rad lets theta_e leave the band.
    # tanh rather than sat: sat's corner at |s3| = phi is a step in the yaw acceleration the
    # wheels are asked for, a 20 V swing where theta_e enters the layer (docs/chattering.md).
    heading_switch: tanh
    heading_boundary_layer: 0.015   # phi, rad
    # 0.015 rad is three times eta3 T at 100 Hz positioning, the turn the switch term asks
    # for in one period. Positioning at 10 Hz (RTK GPS, the hardware emulator) needs that
    # rule, not the number: phi = 0.015 limit-cycled the heading there (+-0.12 rad, the wheels
    # swinging 2.8 rad/s, 42 V). phi >= 3 eta3 dt, dt the pose period as stamped, keeps it at
    # 0.014 rad and 0.4 V (docs/chattering.md, "Positioning slower than the loop").
    heading_layer_periods: 3.0
    # A of (35), 1/s: printed 100. At 100 Hz, A T = 1 leaves the discrete differentiator
    # lightly damped: theta_d' rings where theta_d turns fast (the circle's approach, 3.5 s)
    # and theta_e reached 0.0094 rad of its 0.01 band; A = 50 gives 0.0078 (docs/chattering.md).
    differentiator_bandwidth: 50.0
    differentiator_start: theta_d   # xi1(0) = theta_d(0): no spike of theta_d' at start
    differentiator_discretisation: exact  # forward Euler of (35) diverges at A = 100, 100 Hz
    # At the end of the path the reference stops and (u1, u2) shrinks to the size of the
    # residual errors: its direction is noise there. Hold theta_d below 5 mm/s.
    heading_hold_speed: 0.005       # m/s (only while the reference itself is that slow)
    # a1, a2 scheduled with the reference speed below 0.1 m/s, down to 0.1 of them: on the
    # 0.01 m/s turns a1 = 0.45 m/s asked for 45 times the path speed to correct a millimetre,
    # and the desired heading (30) swung by radians. Under the Monte Carlo's plant mismatch
    # that coupling made the heading loop oscillate on the turns (docs/robustness.md).
    position_gain_speed: 0.1        # m/s
    position_gain_floor: 0.1
    heading_gating: true     # v * max(0, cos(theta_e)): turn toward the path before driving
    max_linear_speed: 0.5    # m/s: a mowing robot's top speed (blades cut at 0.3-0.5 m/s)
    # 3 rad/s: the outer wheel turns at 4.5 rad/s when the robot spins. 4 rad/s was reached in
    # the detour's rest-to-rest start turn while the wheels were at 0.9 of the battery, and
    # leaving that limit swung the voltages by 20 V in 40 ms: with motors 20 % off the nominal
    # ones that start broke the 0.5 V ripple band in 15 of 50 cases (docs/robustness.md).
    max_angular_speed: 3.0   # rad/s
    # 0.8 of the steady speed the motor reaches at 24 V (c U / |b| = 12.4 rad/s): the last
    # 20 % of voltage stays available to the speed loop for disturbances and acceleration.
    max_wheel_speed: 9.9     # rad/s

left_motor_controller:
  ros__parameters:
    control_law: IFPRRL      # (39), the paper's
    surface_gain: 10.0       # c1 of (36), 1/s: not printed; 10 reproduces Figs. 12-13
    eso_bandwidth: 60.0      # omega_o, rad/s: printed
    acceleration_source: observer  # a real robot measures no acceleration: x2 = x2_hat
    voltage_limit: 24.0      # V: the battery. The ESO is fed the clamped voltage.
    # The law needs x1d' and x1d'' (docs/paper_notes.md D1). The 100 Hz staircase is held
    # first-order (a ramp to each sample over one kinematic period), then filtered by three
    # poles at -A: x1d'' then has no steps, and no step of x1d'' / c reaches the voltage
    # (docs/chattering.md: 9.3 / 14.4 V of transient ripple on the circle before, 0.08 / 0.15
    # after). A = 100 1/s: 80 limit-cycles the heading loop (0.09 V jitter), 120 doubles the
    # ripple of the start.
    setpoint_hold: linear
    setpoint_filter_order: 3
    setpoint_filter_bandwidth: 100.0
    # 20 rad/s^2: what 24 V gives a wheel at rest, c U / |a| = 20.4 rad/s^2; the bound also
    # falls with speed to what 0.9 of the battery can still deliver there.
    setpoint_rate_limit: 20.0
    setpoint_voltage_margin: 0.9
    model:                   # nominal motor, Section IV-A; B fitted (mower-sim fit-damping)
      resistance: 2.0
      inductance: 0.02
      inertia: 10.1
      emf_constant: 1.8
      torque_constant: 17.2
      damping: 1.19
    fprrl: {k: 10.0, rho: 0.1, sigma: 0.01, varpi: 0.3, epsilon: 1.0}   # Table 1
    eerl: {k: 0.2, delta: 0.1, alpha: 20.0, p: 10.0, varpi: 0.3, epsilon: 10.0}  # Table 1
    pid: {kp: 8.0, ki: 30.0, kd: 0.0}  # Table 1 (T_I = 30 read as K_i)

right_motor_controller:  # the same as left (rcl parameter files allow no YAML aliases)
  ros__parameters:
    control_law: IFPRRL      # (39), the paper's
    surface_gain: 10.0       # c1 of (36), 1/s: not printed; 10 reproduces Figs. 12-13
    eso_bandwidth: 60.0      # omega_o, rad/s: printed
    acceleration_source: observer  # a real robot measures no acceleration: x2 = x2_hat
    voltage_limit: 24.0      # V: the battery. The ESO is fed the clamped voltage.
    # The law needs x1d' and x1d'' (docs/paper_notes.md D1). The 100 Hz staircase is held
    # first-order (a ramp to each sample over one kinematic period), then filtered by three
    # poles at -A: x1d'' then has no steps, and no step of x1d'' / c reaches the voltage
    # (docs/chattering.md: 9.3 / 14.4 V of transient ripple on the circle before, 0.08 / 0.15
    # after). A = 100 1/s: 80 limit-cycles the heading loop (0.09 V jitter), 120 doubles the
    # ripple of the start.
    setpoint_hold: linear
    setpoint_filter_order: 3
    setpoint_filter_bandwidth: 100.0
    # 20 rad/s^2: what 24 V gives a wheel at rest, c U / |a| = 20.4 rad/s^2; the bound also
    # falls with speed to what 0.9 of the battery can still deliver there.
    setpoint_rate_limit: 20.0
    setpoint_voltage_margin: 0.9
    model:                   # nominal motor, Section IV-A; B fitted (mower-sim fit-damping)
      resistance: 2.0
      inductance: 0.02
      inertia: 10.1
      emf_constant: 1.8
      torque_constant: 17.2
      damping: 1.19
    fprrl: {k: 10.0, rho: 0.1, sigma: 0.01, varpi: 0.3, epsilon: 1.0}   # Table 1
    eerl: {k: 0.2, delta: 0.1, alpha: 20.0, p: 10.0, varpi: 0.3, epsilon: 10.0}  # Table 1
    pid: {kp: 8.0, ki: 30.0, kd: 0.0}  # Table 1 (T_I = 30 read as K_i)


sim_plant:
  ros__parameters:
    # The plant equals the nominal model here; montecarlo runs vary it.
    left_motor: {resistance: 2.0, inductance: 0.02, inertia: 10.1, emf_constant: 1.8,
                 torque_constant: 17.2, damping: 1.19}
    right_motor: {resistance: 2.0, inductance: 0.02, inertia: 10.1, emf_constant: 1.8,
                  torque_constant: 17.2, damping: 1.19}
    substeps: 1              # RK4 at 1 ms: 4e-11 m, 8e-8 rad/s from a 10x finer step (bench)

trajectory_publisher:
  ros__parameters:
    detour:
      # A clothoid of 0.2 m between each stripe and its turn (the arc radius becomes 0.4966 m so
      # the stripes stay 1 m apart): the curvature, and so the wheel speeds, no longer step at
      # the junctions (13 V of junction ripple at 0.1 m/s turns before, 0.03 V after).
      transition_length: 0.2
