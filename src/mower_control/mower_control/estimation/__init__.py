"""The pose estimator: an extended Kalman filter of wheel odometry (7), a gyro and GNSS fixes,
fused at their stamps (``filter``: the kernels; ``history``: late fixes replayed;
``estimator``: parameters, datum and the object the node holds)."""

from mower_control.estimation.estimator import Datum, Estimate, EstimatorParams, PoseEstimator

__all__ = ['Datum', 'Estimate', 'EstimatorParams', 'PoseEstimator']
