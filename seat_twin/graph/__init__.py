"""ROS-free pieces of the node graph, shared by the nodes and the offline commands.

- :mod:`seat_twin.graph.guard`: the twin's input policy (NaN samples, time gaps, stamps going
  backwards, restarted sources), used by the ``twin`` node and by ``seat-twin simulate`` so both
  feed the stepper the same samples.
- :mod:`seat_twin.graph.evaluation`: the ``seat`` node's rolling ISO 2631 evaluation of one
  source (base, seat, backrest channels), also used by ``seat-twin simulate``.
- :mod:`seat_twin.graph.online`: online estimates of the excitation (dominant frequency, level)
  and the end-stop hit counter of the ``constraints`` node.
- :mod:`seat_twin.graph.launcher`: starts / stops the node processes (``seat-twin launch``).
- :mod:`seat_twin.graph.recorder`: records raw CDR messages to an MCAP bag.
"""
