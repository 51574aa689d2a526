"""Helpers of the graph integration tests (real processes, real DDS on the run's own domain).

Every subprocess gets a timeout and is killed (SIGINT, then SIGKILL) if it overstays, so a test
never hangs.
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
FS = 500.0
T0_NS = 1_136_073_600_000_000_000  # 2006-01-01T00:00:00Z, as the bundled bags


def ride(n: int, seed: int = 1, fs: float = FS) -> np.ndarray:
    """Return a ride-like floor acceleration [m/s^2]: 1.6 Hz pitch mode, broadband floor."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) / fs
    x = 1.2 * np.sin(2 * np.pi * 1.6 * t + 0.3) + 0.4 * np.sin(2 * np.pi * 1.75 * t)
    for f in (0.7, 2.3, 3.1, 4.4, 6.0, 8.5):
        x += 0.12 * np.sin(2 * np.pi * f * t + rng.uniform(0, 2 * np.pi))
    x += 0.05 * rng.standard_normal(n)
    fade = np.clip(t / 0.5, 0, 1) * np.clip((t[-1] - t) / 0.5, 0, 1)
    return np.round(x * fade * 2**16) / 2**16


def make_bag(path: Path, duration_s: float, seed: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """Write a /floor/accel AccelStamped bag at 500 Hz; return (t_ns, x)."""
    from seat_twin.bags.io import ACCEL_STAMPED, write_bag

    n = int(round(duration_s * FS))
    t = T0_NS + np.arange(n, dtype=np.int64) * int(1e9 / FS)
    x = ride(n, seed)
    write_bag(path, {'/floor/accel': (ACCEL_STAMPED, t, x)}, frame_id='floor')
    return t, x


def seat_twin(*args, timeout: float = 120.0) -> subprocess.CompletedProcess:
    """``seat-twin ARGS`` as a subprocess (killed after ``timeout``)."""
    return subprocess.run([sys.executable, '-m', 'seat_twin.cli.main', *map(str, args)],
                          capture_output=True, text=True, timeout=timeout, cwd=ROOT)


class Proc:
    """A background subprocess with a hard deadline; use as a context manager."""

    def __init__(self, cmd, timeout: float, log: Path | None = None) -> None:
        self.deadline = time.monotonic() + timeout
        self.log = log
        out = open(log, 'wb') if log else subprocess.PIPE
        self.p = subprocess.Popen([str(c) for c in cmd], stdout=out,
                                  stderr=subprocess.STDOUT if log else subprocess.PIPE,
                                  cwd=ROOT, start_new_session=True, text=True)
        if log:
            out.close()

    def alive(self) -> bool:
        return self.p.poll() is None

    def interrupt(self) -> None:
        if self.alive():
            self.p.send_signal(signal.SIGINT)

    def finish(self, timeout: float | None = None) -> tuple[int, str, str]:
        """Wait (at most until the deadline / ``timeout``), kill if needed; (rc, out, err)."""
        left = self.deadline - time.monotonic() if timeout is None else timeout
        try:
            out, err = self.p.communicate(timeout=max(left, 0.1))
        except subprocess.TimeoutExpired:
            self.p.send_signal(signal.SIGINT)
            try:
                out, err = self.p.communicate(timeout=10)
            except subprocess.TimeoutExpired:
                os.killpg(self.p.pid, signal.SIGKILL)
                out, err = self.p.communicate(timeout=10)
            raise AssertionError(
                f'{self.p.args[:4]} overstayed its deadline; stderr:\n{err}') from None
        return self.p.returncode, out or '', err or ''

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        if self.alive():
            self.p.send_signal(signal.SIGINT)
            try:
                self.p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                os.killpg(self.p.pid, signal.SIGKILL)
                self.p.wait(timeout=10)


def launch_cmd(*args) -> list:
    return [sys.executable, '-m', 'seat_twin.cli.main', 'launch', *args]


def node_cmd(module: str, *ros_args) -> list:
    return [sys.executable, '-m', f'seat_twin.nodes.{module}', '--ros-args', *ros_args]


def last_json(stdout: str, stderr: str | None = None, rc: int | None = None) -> dict:
    """Return the last JSON line of a command's stdout; without one, fail with its rc, stderr."""
    lines = [ln for ln in stdout.splitlines() if ln.startswith('{')]
    assert lines, (f'no JSON on stdout (rc {rc}):\n{stdout}'
                   + ('' if stderr is None else f'\nstderr (end):\n{stderr[-4000:]}'))
    return json.loads(lines[-1])


class Listener:
    """An in-test rclpy node on the run's domain: latest diagnostics statuses by name."""

    def __init__(self, name: str = 'graph_test_listener') -> None:
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor

        self.ctx = Context()
        rclpy.init(context=self.ctx, domain_id=int(os.environ['ROS_DOMAIN_ID']))
        self.node = rclpy.create_node(f'{name}_{os.getpid()}', context=self.ctx)
        self.ex = SingleThreadedExecutor(context=self.ctx)
        self.ex.add_node(self.node)
        self.status: dict[str, dict] = {}
        self.node.create_subscription(DiagnosticArray, '/diagnostics', self._on, 100)

    def _on(self, msg) -> None:
        for st in msg.status:
            self.status[st.name] = {kv.key: kv.value for kv in st.values}

    def get(self, name: str, key: str, default=None):
        v = self.status.get(name, {}).get(key)
        if v is None:
            return default
        try:
            return float(v)
        except ValueError:
            return v

    def spin(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.ex.spin_once(timeout_sec=0.02)

    def wait_for(self, cond, timeout: float, what: str, procs=()) -> None:
        end = time.monotonic() + timeout
        while not cond():
            for p in procs:
                if not p.alive():
                    rc, out, err = p.finish(5)
                    raise AssertionError(f'{what}: process exited early ({rc}):\n{out}\n{err}')
            if time.monotonic() > end:
                raise AssertionError(f'{what}: not reached within {timeout} s; statuses '
                                     f'{ {k: v for k, v in self.status.items() if "input" in k} }')
            self.ex.spin_once(timeout_sec=0.05)

    def close(self) -> None:
        import rclpy

        self.ex.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.ctx)
