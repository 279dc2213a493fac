"""The closed loop in one process: the simulator, the scenarios and their scores, chunked
scoring of long missions, the bands, and what a run is judged by (``metrics``, ``coverage``).
"""
