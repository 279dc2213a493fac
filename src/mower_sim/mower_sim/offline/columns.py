"""The columns of the offline runs' records, by name and, for the compiled loops, by number
(numba reads module-level ints as constants)."""

# Columns of the per-motor-step record (tracking runs).
MOTOR_COLUMNS = ('t', 'voltage_left', 'voltage_right', 'command_left', 'command_right',
                 'speed_left', 'speed_right', 'setpoint_left', 'setpoint_right',
                 'filtered_left', 'filtered_right', 'disturbance_left', 'disturbance_right',
                 'estimate_left', 'estimate_right')
# Columns of the per-odometry-step record (tracking runs).
# ``x, y, theta``: the pose the kinematic controller tracked (the estimator's published pose
# with sensing); ``true_*``: the plant's (the same without sensing); ``position_std``: the
# estimate's [m]; ``filter_*`` and ``var_*``, ``cov_*``: the filter's own state and its
# covariance (zero without sensing).
KIN_COLUMNS = ('t', 'x', 'y', 'theta', 'x_ref', 'y_ref', 'yaw_ref', 'x_error', 'y_error',
               'heading_error', 'desired_heading', 'linear_speed', 'angular_speed',
               'limit_scale', 'true_x', 'true_y', 'true_theta', 'position_std', 'filter_x',
               'filter_y', 'filter_theta', 'var_x', 'cov_xy', 'var_y', 'cov_x_theta',
               'cov_y_theta', 'var_theta')
# Columns of a motor-only run.
SINGLE_COLUMNS = ('t', 'speed', 'voltage', 'command', 'setpoint', 'surface', 'speed_error',
                  'disturbance_estimate', 'disturbance')

# Column numbers by name, for the compiled loops.
_M = MOTOR_COLUMNS.index
RM_T, RM_VOLTAGE_L, RM_VOLTAGE_R, RM_COMMAND_L, RM_COMMAND_R = (
    _M('t'), _M('voltage_left'), _M('voltage_right'), _M('command_left'), _M('command_right'))
RM_SPEED_L, RM_SPEED_R, RM_SETPOINT_L, RM_SETPOINT_R = (
    _M('speed_left'), _M('speed_right'), _M('setpoint_left'), _M('setpoint_right'))
RM_FILTERED_L, RM_FILTERED_R, RM_DIST_L, RM_DIST_R, RM_ESTIMATE_L, RM_ESTIMATE_R = (
    _M('filtered_left'), _M('filtered_right'), _M('disturbance_left'),
    _M('disturbance_right'), _M('estimate_left'), _M('estimate_right'))
_K = KIN_COLUMNS.index
RK_T, RK_X, RK_Y, RK_THETA, RK_X_REF, RK_Y_REF, RK_YAW_REF = (
    _K('t'), _K('x'), _K('y'), _K('theta'), _K('x_ref'), _K('y_ref'), _K('yaw_ref'))
RK_X_ERROR, RK_Y_ERROR, RK_HEADING_ERROR, RK_DESIRED_HEADING = (
    _K('x_error'), _K('y_error'), _K('heading_error'), _K('desired_heading'))
RK_LINEAR, RK_ANGULAR, RK_SCALE = _K('linear_speed'), _K('angular_speed'), _K('limit_scale')
RK_TRUE_X, RK_TRUE_Y, RK_TRUE_THETA, RK_STD = (_K('true_x'), _K('true_y'), _K('true_theta'),
                                               _K('position_std'))
RK_FILTER = _K('filter_x')          # then filter_y, filter_theta, and the covariance terms
_S = SINGLE_COLUMNS.index
RS_T, RS_SPEED, RS_VOLTAGE, RS_COMMAND, RS_SETPOINT, RS_SURFACE, RS_ERROR, RS_ESTIMATE, RS_DIST = (
    _S('t'), _S('speed'), _S('voltage'), _S('command'), _S('setpoint'), _S('surface'),
    _S('speed_error'), _S('disturbance_estimate'), _S('disturbance'))
