"""Plane geometry of the flight: Dubins paths (``dubins``, ``dubins_path``), reference paths
made of them (``reference_path``), their sampled tables and the projection onto them
(``reference_table``), and the laws that follow them (``path_following``).

Each compiled kernel (``_*_kernel.py``) sits beside the module whose formulas it runs.
No RL library is imported here.
"""
