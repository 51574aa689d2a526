"""``seat-twin param``: list, get and set a running node's parameters (no ros2 CLI in the wheels).

``seat-twin param list NODE``, ``seat-twin param get NODE NAME``,
``seat-twin param set NODE NAME VALUE`` through the node's parameter services
(``rclpy.parameter_client.AsyncParameterClient``), every call bounded by ``--timeout``.

``set`` converts VALUE to the type the parameter has now (double, integer, bool, string, arrays
as YAML ``[a, b]``), so ``3400`` sets a double parameter to 3400.0 instead of being rejected as
an integer. A rejected value prints the node's reason and exits with status 1; a node that does
not answer exits with status 3.
"""
from __future__ import annotations

import sys


def register(subparsers) -> None:
    """Add ``param`` with ``list``, ``get`` and ``set``."""
    p = subparsers.add_parser(
        'param', help='list / get / set parameters of a running node (e.g. the twin)',
        description="Parameters of a running node through its parameter services, e.g. "
                    "'seat-twin param set twin suspension.stiffness 3400'.")
    sub = p.add_subparsers(dest='param_command', metavar='SUBCOMMAND')
    p.set_defaults(func=lambda args: (p.print_help(), 1)[1])
    ls = sub.add_parser('list', help="names and values of the node's parameters")
    ls.add_argument('node', metavar='NODE', help='node name, e.g. twin or /ns/twin')
    ls.add_argument('--json', action='store_true', help='one JSON object name -> value')
    ls.add_argument('--timeout', type=float, default=10.0, metavar='S',
                   help='seconds to wait for the node and for each answer (default 10)')
    ls.set_defaults(func=run)
    g = sub.add_parser('get', help='value of one parameter')
    g.add_argument('node', metavar='NODE')
    g.add_argument('name', metavar='NAME', help='e.g. suspension.stiffness')
    g.add_argument('--json', action='store_true')
    g.add_argument('--timeout', type=float, default=10.0, metavar='S',
                   help='seconds to wait for the node and for each answer (default 10)')
    g.set_defaults(func=run)
    s = sub.add_parser('set', help='set one parameter (validated by the node)')
    s.add_argument('node', metavar='NODE')
    s.add_argument('name', metavar='NAME')
    s.add_argument('value', metavar='VALUE', help="e.g. 3400, true, whole, '[twin, rig]'")
    s.add_argument('--json', action='store_true')
    s.add_argument('--timeout', type=float, default=10.0, metavar='S',
                   help='seconds to wait for the node and for each answer (default 10)')
    s.set_defaults(func=run)


def value_of(pv):
    """rcl_interfaces/ParameterValue -> python value."""
    from rcl_interfaces.msg import ParameterType as T

    return {
        T.PARAMETER_NOT_SET: lambda: None, T.PARAMETER_BOOL: lambda: pv.bool_value,
        T.PARAMETER_INTEGER: lambda: pv.integer_value, T.PARAMETER_DOUBLE: lambda: pv.double_value,
        T.PARAMETER_STRING: lambda: pv.string_value,
        T.PARAMETER_BYTE_ARRAY: lambda: list(pv.byte_array_value),
        T.PARAMETER_BOOL_ARRAY: lambda: list(pv.bool_array_value),
        T.PARAMETER_INTEGER_ARRAY: lambda: list(pv.integer_array_value),
        T.PARAMETER_DOUBLE_ARRAY: lambda: list(pv.double_array_value),
        T.PARAMETER_STRING_ARRAY: lambda: list(pv.string_array_value),
    }[pv.type]()


def convert(text: str, ptype: int, name: str):
    """VALUE text -> python value of the parameter's current type (ParameterError if not)."""
    import yaml
    from rcl_interfaces.msg import ParameterType as T

    from seat_twin.errors import ParameterError

    try:
        if ptype == T.PARAMETER_DOUBLE:
            return float(text)
        if ptype == T.PARAMETER_INTEGER:
            return int(text)
        if ptype == T.PARAMETER_BOOL:
            low = text.strip().lower()
            if low in ('true', '1', 'yes', 'on'):
                return True
            if low in ('false', '0', 'no', 'off'):
                return False
            raise ValueError(text)
        if ptype == T.PARAMETER_STRING:
            return text
        val = yaml.safe_load(text)
        if not isinstance(val, list):
            raise ValueError(text)
        if ptype == T.PARAMETER_DOUBLE_ARRAY:
            return [float(v) for v in val]
        if ptype == T.PARAMETER_INTEGER_ARRAY:
            return [int(v) for v in val]
        if ptype == T.PARAMETER_BOOL_ARRAY:
            return [bool(v) for v in val]
        if ptype == T.PARAMETER_STRING_ARRAY:
            return [str(v) for v in val]
    except (TypeError, ValueError):
        pass
    kinds = {T.PARAMETER_DOUBLE: 'a number', T.PARAMETER_INTEGER: 'an integer',
             T.PARAMETER_BOOL: 'true or false', T.PARAMETER_STRING: 'a string'}
    raise ParameterError(f'{name}: {text!r} is not {kinds.get(ptype, "a YAML list")} '
                         f'(the type the parameter has now)')


class ParamClient:
    """A short-lived rclpy node with an AsyncParameterClient on ``remote``."""

    def __init__(self, remote: str, timeout_s: float) -> None:
        import os

        import rclpy
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.parameter_client import AsyncParameterClient

        self.timeout_s = timeout_s
        self.remote = remote if remote.startswith('/') else '/' + remote
        self.ctx = Context()
        rclpy.init(context=self.ctx)
        self.node = rclpy.create_node(f'seat_twin_param_{os.getpid()}', context=self.ctx)
        self.executor = SingleThreadedExecutor(context=self.ctx)
        self.executor.add_node(self.node)
        self.client = AsyncParameterClient(self.node, self.remote)
        self.pending = False

    def wait(self, future, what: str):
        from seat_twin.errors import SeatTwinError

        self.pending = True
        self.executor.spin_until_future_complete(future, timeout_sec=self.timeout_s)
        if not future.done():
            raise NodeTimeout(f'{self.remote}: no answer to {what} within {self.timeout_s:g} s')
        self.pending = False
        exc = future.exception()
        if exc is not None:
            raise SeatTwinError(f'{self.remote}: {what} failed: {exc}')
        return future.result()

    def ready(self) -> None:
        import time

        deadline = time.monotonic() + self.timeout_s
        while not self.client.services_are_ready():
            if time.monotonic() > deadline:
                raise NodeTimeout(f'node {self.remote} not found (its parameter services did '
                                  f'not appear within {self.timeout_s:g} s; is it running, on '
                                  'this ROS_DOMAIN_ID?)')
            self.executor.spin_once(timeout_sec=0.05)

    def close(self) -> None:
        import rclpy

        # a node whose client still waits for an answer may hang in destroy_node (ROS_NOTES):
        # skip destroying it then, the context shutdown frees everything
        try:
            self.executor.shutdown(timeout_sec=1.0)
            if not self.pending:
                self.node.destroy_node()
        finally:
            rclpy.try_shutdown(context=self.ctx)


class NodeTimeout(Exception):
    pass


def run(args) -> int:
    from rclpy.parameter import Parameter

    from seat_twin.cli._common import print_json
    from seat_twin.errors import ParameterError

    pc = ParamClient(args.node, args.timeout)
    try:
        pc.ready()
        cmd = args.param_command
        if cmd == 'list':
            res = pc.wait(pc.client.list_parameters(), 'list_parameters')
            names = sorted(res.result.names)
            vals = pc.wait(pc.client.get_parameters(names), 'get_parameters').values
            out = {n: value_of(v) for n, v in zip(names, vals)}
            if args.json:
                print_json(out)
            else:
                for n, v in out.items():
                    print(f'{n}: {v!r}' if isinstance(v, str) else f'{n}: {v}')
            return 0
        got = pc.wait(pc.client.get_parameters([args.name]), 'get_parameters').values
        from rcl_interfaces.msg import ParameterType as T
        if not got or got[0].type == T.PARAMETER_NOT_SET:
            print(f'seat-twin param: error: node {pc.remote} has no parameter {args.name!r}',
                  file=sys.stderr)
            return 1
        if cmd == 'get':
            val = value_of(got[0])
            if args.json:
                print_json({args.name: val})
            else:
                print(val)
            return 0
        value = convert(args.value, got[0].type, args.name)
        res = pc.wait(pc.client.set_parameters([Parameter(args.name, value=value)]),
                      'set_parameters').results[0]
        if args.json:
            print_json({'name': args.name, 'value': value, 'successful': bool(res.successful),
                        'reason': res.reason})
        if not res.successful:
            if not args.json:
                print(f'seat-twin param: {pc.remote} rejected {args.name} = {value!r}: '
                      f'{res.reason}', file=sys.stderr)
            return 1
        if not args.json:
            print(f'{args.name} = {value!r} set on {pc.remote}')
        return 0
    except NodeTimeout as exc:
        print(f'seat-twin param: error: {exc}', file=sys.stderr)
        return 3
    except ParameterError as exc:
        print(f'seat-twin param: error: {exc}', file=sys.stderr)
        return 2
    finally:
        pc.close()
