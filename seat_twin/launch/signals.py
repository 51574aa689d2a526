"""How the long-running tools stop: Ctrl-C (SIGINT) and SIGTERM raise KeyboardInterrupt.

Both are installed explicitly. A tool started in the background of a non-interactive shell
inherits SIGINT *ignored* (POSIX: asynchronous commands without job control), and Python
then installs no handler of its own; rclpy's handler would only chain to that. The nodes
have their own flag-setting handler (:class:`seat_twin.nodes._common._StopRequest`), the
rig simulator its own stop flag.
"""
from __future__ import annotations

import signal


def _raise_interrupt(signum, frame):
    raise KeyboardInterrupt


def install_stop_signals() -> dict:
    """Make SIGINT and SIGTERM raise KeyboardInterrupt; return the handlers replaced."""
    return {signal.SIGINT: signal.signal(signal.SIGINT, signal.default_int_handler),
            signal.SIGTERM: signal.signal(signal.SIGTERM, _raise_interrupt)}


def restore_signals(old: dict) -> None:
    """Put back the handlers :func:`install_stop_signals` replaced."""
    for sig, handler in old.items():
        signal.signal(sig, handler)


__all__ = ['install_stop_signals', 'restore_signals']
