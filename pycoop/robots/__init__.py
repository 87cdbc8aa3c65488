"""Robot descriptions shipped with pycoop (mesh-free URDF files; ``resources.files("pycoop.robots")``).

``ur5.urdf``: Universal Robots UR5 (CB3) from the published DH table and ur_description's inertial
values; its header comment names the sources and how they differ from UR's own dynamics.

``panda.urdf``: Franka Emika Panda with its hand, franka_description's kinematics and inertial
values (Apache License 2.0) without meshes; its header comment names the source.
"""
