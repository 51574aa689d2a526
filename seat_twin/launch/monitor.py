"""Follow the graph's ``/diagnostics`` from a short-lived node (``seat-twin monitor``)."""
from __future__ import annotations

import os
import time


class DiagnosticsWatcher:
    """A node in its own context that keeps the last status of every diagnostic name.

    Parameters
    ----------
    namespace : str
        ROS namespace of the graph (``''`` = the root; ``/rig_a`` for ``launch --namespace
        rig_a``).

    Attributes
    ----------
    statuses : dict of str to dict of str
        Status name -> its key/value pairs (values as published, strings).
    levels : dict of str to int
        Status name -> level (0 OK, 1 WARN, 2 ERROR, 3 STALE).
    messages : dict of str to str
        Status name -> its message.
    arrived : dict of str to float
        Status name -> ``time.monotonic()`` of its last arrival (heartbeat ages).
    done : bool or None
        The latched ``excitation/done`` (None: never heard).
    samples_in_changed : float or None
        ``time.monotonic()`` when the twin's ``samples_in`` last grew (data age when the twin
        does not report ``data_age_s`` itself).
    """

    def __init__(self, namespace: str = '') -> None:
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.signals import SignalHandlerOptions
        from std_msgs.msg import Bool

        from seat_twin.nodes._common import LATCHED_QOS, RESULT_QOS

        self.statuses: dict[str, dict[str, str]] = {}
        self.levels: dict[str, int] = {}
        self.messages: dict[str, str] = {}
        self.arrived: dict[str, float] = {}
        self.done: bool | None = None
        self.samples_in_changed: float | None = None
        self._samples_in: str | None = None
        self.started = time.monotonic()
        self.ctx = Context()
        # the tool using it decides how it stops (seat_twin.launch.signals), not rclpy
        rclpy.init(context=self.ctx, signal_handler_options=SignalHandlerOptions.NO)
        self.node = rclpy.create_node(f'seat_twin_monitor_{os.getpid()}',
                                      namespace=namespace or '/', context=self.ctx)
        self.node.create_subscription(DiagnosticArray, 'diagnostics', self._on_diag, RESULT_QOS)
        self.node.create_subscription(Bool, 'excitation/done', self._on_done, LATCHED_QOS)
        self.executor = SingleThreadedExecutor(context=self.ctx)
        self.executor.add_node(self.node)

    def _on_diag(self, msg) -> None:
        now = time.monotonic()
        for st in msg.status:
            self.statuses[st.name] = {kv.key: kv.value for kv in st.values}
            self.levels[st.name] = st.level[0] if isinstance(st.level, bytes) else int(st.level)
            self.messages[st.name] = st.message
            self.arrived[st.name] = now
            if st.name == 'twin: input':
                n = self.statuses[st.name].get('samples_in')
                if n != self._samples_in:
                    self._samples_in = n
                    self.samples_in_changed = now

    def _on_done(self, msg) -> None:
        self.done = bool(msg.data)

    def ages(self) -> dict[str, float]:
        """Seconds since each status last arrived."""
        now = time.monotonic()
        return {k: now - t for k, t in self.arrived.items()}

    def spin_once(self, timeout_s: float) -> None:
        """Handle what arrived, waiting up to ``timeout_s`` seconds."""
        self.executor.spin_once(timeout_sec=timeout_s)

    def close(self) -> None:
        """Destroy the node and shut its context down."""
        import rclpy

        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.ctx)


__all__ = ['DiagnosticsWatcher']
