"""rclpy nodes of the twin graph: thin shells over the ROS-free core.

Executables (console scripts / ``python -m seat_twin.nodes.<name>``): ``excitation``, ``twin``,
``seat``, ``constraints``.
"""
