"""The parameter files (``files``: scenarios and profiles), read as rcl reads them
(``param_yaml``), merged per node of the graph (``graph_parameters``).
"""
