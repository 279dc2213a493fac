"""Control core of the lawn-mowing robot (pure numpy/numba; no ROS imports).

Song et al., "Trajectory Tracking Strategy for Sliding Mode Control With Double Closed-Loop
for Lawn Mowing Robot Based on ESO", IEEE Access 10, 2022. Equation numbers in this package
are the paper's.
"""
