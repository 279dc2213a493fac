"""Control core of the lawn-mowing robot (plain Python kernels, compiled offline; no ROS).

Song et al., "Trajectory Tracking Strategy for Sliding Mode Control With Double Closed-Loop
for Lawn Mowing Robot Based on ESO", IEEE Access 10, 2022. Equation numbers in this package
are the paper's.
"""
