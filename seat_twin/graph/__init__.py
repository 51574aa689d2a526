"""ROS-free pieces of the node graph, shared by the nodes and the offline commands.

- :mod:`seat_twin.graph.guard`: the twin's input policy (NaN samples, time gaps, stamps going
  backwards, restarted sources), used by the ``twin`` node and by ``seat-twin simulate`` so both
  feed the stepper the same samples.
- :mod:`seat_twin.bags.rate`: the one sample-rate estimator (declared rate, else a robust fit
  of stamp on grid index; streaming schedule shared by the live and offline twins), also used
  by ``seat``, ``iso`` and ``gap``.
- :mod:`seat_twin.graph.evaluation`: the ``seat`` node's rolling ISO 2631 evaluation of one
  source (base, seat, backrest channels), also used by ``seat-twin simulate``.
- :mod:`seat_twin.graph.online`: online estimates of the excitation (dominant frequency, level)
  and the end-stop hit counter of the ``constraints`` node.
- :mod:`seat_twin.graph.chain`: the offline twin (guard → stepper → evaluation) in one call,
  used by ``seat-twin simulate``, the gap diagnoser and the design tools.
- :mod:`seat_twin.graph.blocks`: the block transport format between the graph's nodes.
- :mod:`seat_twin.graph.recording`: topic types of the graph and reading its recordings back.
- :mod:`seat_twin.graph.config`: the twin's parameters from a graph parameters file.

Nothing here imports rclpy: the nodes (:mod:`seat_twin.nodes`) and the launcher
(:mod:`seat_twin.launch`) are the ROS shells around these pieces.
"""
