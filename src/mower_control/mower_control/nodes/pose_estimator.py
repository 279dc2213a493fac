"""placeholder"""
class PoseEstimatorNode:
    pass
