"""The node graph: which nodes run where (``layouts``), their processes and ``/dev/shm``, and
``mower-launch`` (``launcher``, which hosts the monitor node of ``mower_sim.nodes``).
"""
