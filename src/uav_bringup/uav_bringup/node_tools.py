"""
``uav-param`` and ``uav-node``: parameters and graph introspection, like ``ros2 param``/``node``.

ros2cli has no wheels (../shared/TOOLCHAIN.md), so these two commands cover what users run live:

- ``uav-param list NODE``, ``get NODE NAME``, ``set NODE NAME VALUE``, ``dump NODE [-o FILE]``
  and ``load NODE FILE``, over the standard parameter services (``rclpy.parameter_client``).
  A set the node refuses prints the node's own reason (its range check, the same the node
  applies at start) and exits 1; the old value stays. ``dump`` writes a parameters file in the
  ROS format (``<node>: ros__parameters: ...``) that the node accepts as ``--params-file``.
- ``uav-node list`` and ``uav-node info NODE``: the nodes of the graph; a node's publishers,
  subscribers and services with their types. ``uav-node lifecycle NODE [TRANSITION]`` prints a
  lifecycle node's state, or applies configure/activate/deactivate/cleanup (``ros2
  lifecycle get``/``set``).

VALUE is YAML (``0.02``, ``true``, ``bands``, ``[1.0, 2.0]``). Every command waits for
discovery up to ``--spin-time`` seconds (no daemon).
"""

import argparse
import sys
import time

from rcl_interfaces.msg import ParameterType
from rclpy.node import Node
from rclpy.parameter import Parameter, parameter_value_to_python
import yaml

from uav_bringup.cli_common import ToolError, make_executor, run_tool, spin_until

DEFAULT_SPIN_TIME = 5.0     # [s] longest wait for the node and its services


def _fqn(name):
    name = str(name).strip()
    if not name:
        raise ToolError('empty node name')
    return name if name.startswith('/') else '/' + name


def _tool_node(prog):
    return Node(prog.replace('-', '_'), enable_rosout=False, start_parameter_services=False)


def _wait_for_node(node, executor, fqn, timeout):
    def seen():
        return fqn in {f'{ns.rstrip("/")}/{n}' for n, ns in node.get_node_names_and_namespaces()}

    if not spin_until(executor, seen, timeout=timeout):
        known = sorted(f'{ns.rstrip("/")}/{n}' for n, ns in node.get_node_names_and_namespaces())
        raise ToolError(f'node {fqn} not found after {timeout:g} s; nodes: {known or "none"}')


#: [s] a node's endpoint lists must stay unchanged this long before `info` prints them
SETTLE_S = 0.5


def _settled_endpoints(executor, readers, timeout):
    """
    Return the node's endpoint lists once discovery has delivered them, or at ``timeout``.

    A node appears in the graph before all its endpoints do (its readers and its writers are
    announced separately, and on a loaded machine seconds apart): wait until every list is
    non-empty and none has changed for SETTLE_S (a node without, say, subscribers then takes
    the whole ``timeout``).
    """
    state = {'lists': [r() for r in readers], 'since': time.monotonic()}

    def settled():
        now = [r() for r in readers]
        if now != state['lists']:
            state['lists'], state['since'] = now, time.monotonic()
        return all(now) and time.monotonic() - state['since'] >= SETTLE_S

    spin_until(executor, settled, timeout=timeout)
    return state['lists']


#: [s] an unanswered service request is sent again after this long (see _call)
RESEND_S = 2.0


def _call(executor, request, timeout, what):
    """
    Send ``request()`` (it returns the future of a service call) and return its answer.

    A request is sent again every RESEND_S until ``timeout``: right after discovery a server
    can see our request before its response writer has matched our reader, and Fast DDS then
    drops the response after 100 ms ("failed to send response (timeout)", ros2/rmw_fastrtps
    #467 and #704). Every request of this tool is idempotent (list, get, set to one value).
    """
    deadline = time.monotonic() + timeout
    while True:
        future = request()
        left = deadline - time.monotonic()
        if spin_until(executor, future.done, timeout=max(0.0, min(RESEND_S, left))):
            return future.result()
        if time.monotonic() >= deadline:
            raise ToolError(f'{what}: no answer within {timeout:g} s')


# -- uav-param ---------------------------------------------------------------------------------

def _client(node, executor, fqn, timeout):
    from rclpy.parameter_client import AsyncParameterClient

    _wait_for_node(node, executor, fqn, timeout)
    client = AsyncParameterClient(node, fqn)
    if not spin_until(executor, client.services_are_ready, timeout=timeout):
        raise ToolError(f'node {fqn} offers no parameter services')
    return client


def _names(executor, client, timeout):
    res = _call(executor, lambda: client.list_parameters([], 0), timeout, 'list_parameters')
    return sorted(res.result.names)


def _values(executor, client, names, timeout):
    """Values of the parameters that are set (an array declared empty has none: skipped)."""
    res = _call(executor, lambda: client.get_parameter_types(names), timeout,
                'get_parameter_types')
    names = [n for n, k in zip(names, res.types, strict=True)
             if k != ParameterType.PARAMETER_NOT_SET]
    if not names:
        return {}
    res = _call(executor, lambda: client.get_parameters(names), timeout, 'get_parameters')
    return {n: parameter_value_to_python(v) for n, v in zip(names, res.values, strict=True)}


def _parse_value(text, current_type):
    try:
        value = yaml.safe_load(text)
    except yaml.YAMLError as err:
        raise ToolError(f'value {text!r} is not YAML: {err}') from None
    if current_type == ParameterType.PARAMETER_DOUBLE and isinstance(value, int) \
            and not isinstance(value, bool):
        value = float(value)          # 2 for a double parameter means 2.0
    if current_type == ParameterType.PARAMETER_STRING and not isinstance(value, str):
        value = str(text)
    return value


def _dump_yaml(fqn, values):
    node_key = fqn.rsplit('/', 1)[-1]
    return yaml.safe_dump({node_key: {'ros__parameters': {
        k: list(v) if isinstance(v, tuple) else v for k, v in sorted(values.items())}}},
        sort_keys=False, default_flow_style=False)


def param_main(argv=None):
    p = argparse.ArgumentParser(prog='uav-param', description=__doc__.split('\n\n')[0])
    p.add_argument('--spin-time', type=float, default=DEFAULT_SPIN_TIME,
                   help=f'longest wait for the node [s] (default {DEFAULT_SPIN_TIME:g})')
    sub = p.add_subparsers(dest='verb', required=True)
    sub.add_parser('list', help='names of the parameters of NODE').add_argument('node')
    g = sub.add_parser('get', help='value of one parameter')
    g.add_argument('node')
    g.add_argument('name')
    s = sub.add_parser('set', help='set one parameter (the node checks it)')
    s.add_argument('node')
    s.add_argument('name')
    s.add_argument('value', help='YAML value')
    d = sub.add_parser('dump', help='all parameters as a params file')
    d.add_argument('node')
    d.add_argument('-o', '--output', default=None, help='write to this file (default stdout)')
    lo = sub.add_parser('load', help='set the parameters of a params file')
    lo.add_argument('node')
    lo.add_argument('file')
    args = p.parse_args(argv)

    def body():
        node = _tool_node('uav-param')
        executor = make_executor(node)
        try:
            fqn = _fqn(args.node)
            client = _client(node, executor, fqn, args.spin_time)
            t = args.spin_time
            if args.verb == 'list':
                for name in _names(executor, client, t):
                    print(f'  {name}')
            elif args.verb == 'get':
                values = _values(executor, client, [args.name], t)
                if args.name not in values:
                    raise ToolError(f'{fqn} has no parameter {args.name!r} set')
                print(yaml.safe_dump(values[args.name], default_flow_style=True).strip()
                      .removesuffix('...').strip())
            elif args.verb == 'set':
                res = _call(executor, lambda: client.get_parameter_types([args.name]), t, 'types')
                kind = res.types[0]
                if kind == ParameterType.PARAMETER_NOT_SET:
                    raise ToolError(f'{fqn} has no parameter {args.name!r}')
                value = _parse_value(args.value, kind)
                param = Parameter(args.name, value=value)
                out = _call(executor, lambda: client.set_parameters([param]), t,
                            'set_parameters')
                r = out.results[0]
                if not r.successful:
                    raise ToolError(f'{fqn} refused {args.name}={args.value}: {r.reason}')
                print(f'set {args.name} = {value!r}')
            elif args.verb == 'dump':
                values = _values(executor, client, _names(executor, client, t), t)
                text = _dump_yaml(fqn, values)
                if args.output:
                    with open(args.output, 'w') as fh:
                        fh.write(text)
                    print(f'wrote {len(values)} parameters of {fqn} to {args.output}')
                else:
                    print(text, end='')
            else:
                from uav_common.yamlsafe import YamlFileError, load_file
                try:
                    data = load_file(args.file, 'parameters file')
                except YamlFileError as err:
                    raise ToolError(str(err)) from None
                key = fqn.rsplit('/', 1)[-1]
                section = (data or {}).get(key) or (data or {}).get(fqn) or \
                    (data or {}).get('/**') or {}
                params = section.get('ros__parameters', {}) if isinstance(section, dict) else {}
                if not params:
                    raise ToolError(f'{args.file}: no ros__parameters for {key}')
                read_only = {'use_sim_time'}
                todo = [Parameter(k, value=v) for k, v in params.items() if k not in read_only]
                out = _call(executor, lambda: client.set_parameters(todo), t, 'set_parameters')
                bad = [f'{q.name}: {r.reason}' for q, r in zip(todo, out.results, strict=True)
                       if not r.successful]
                for line in bad:
                    print(f'refused {line}', file=sys.stderr)
                print(f'set {len(todo) - len(bad)} of {len(todo)} parameters of {fqn}')
                return 1 if bad else 0
            return 0
        finally:
            node.destroy_node()

    return run_tool('uav-param', body)


# -- uav-node ----------------------------------------------------------------------------------

#: Transitions ``uav-node lifecycle NODE TRANSITION`` applies (uav_bringup.lifecycle).
TRANSITION_NAMES = ('configure', 'activate', 'deactivate', 'cleanup')


def _lifecycle(node, executor, fqn, transition, timeout):
    """Print a lifecycle node's state, or apply ``transition`` and print the new state."""
    from uav_bringup.lifecycle import LifecycleManager

    manager = LifecycleManager(node, lambda t: executor.spin_once(timeout_sec=t))
    state = manager.states([fqn], timeout)[fqn]
    if state is None:
        raise ToolError(f'node {fqn} answers no {fqn}/get_state: not a lifecycle node?')
    if transition is None:
        print(state)
        return 0
    done = manager.change([fqn], transition, timeout)[fqn]
    after = manager.states([fqn], timeout)[fqn]
    if not done:
        print(f'{fqn}: {transition} ' + ('refused' if done is False else 'not answered') +
              f' in state {state}; now {after} (the node logs why)', file=sys.stderr)
        return 1
    print(f'{fqn}: {transition}: {state} -> {after}')
    return 0


def node_main(argv=None):
    p = argparse.ArgumentParser(prog='uav-node', description='Nodes of the ROS graph, and '
                                "one node's publishers, subscribers and services.")
    p.add_argument('--spin-time', type=float, default=2.0,
                   help='discovery time [s] (default 2; info stops waiting once found)')
    sub = p.add_subparsers(dest='verb', required=True)
    sub.add_parser('list', help='the nodes of the graph')
    i = sub.add_parser('info', help="a node's publishers, subscribers and services")
    i.add_argument('node')
    lc = sub.add_parser('lifecycle', help="a lifecycle node's state, or apply a transition "
                        '(like ros2 lifecycle get/set)')
    lc.add_argument('node')
    lc.add_argument('transition', nargs='?', choices=TRANSITION_NAMES,
                    help='apply this transition; without: print the state')
    args = p.parse_args(argv)

    def body():
        node = _tool_node('uav-node')
        executor = make_executor(node)
        me = node.get_fully_qualified_name()
        try:
            if args.verb == 'list':
                spin_until(executor, lambda: False, timeout=args.spin_time)
                names = sorted({f'{ns.rstrip("/")}/{n}'
                                for n, ns in node.get_node_names_and_namespaces()} - {me})
                for name in names:
                    print(name)
                return 0
            fqn = _fqn(args.node)
            _wait_for_node(node, executor, fqn, max(args.spin_time, DEFAULT_SPIN_TIME))
            if args.verb == 'lifecycle':
                return _lifecycle(node, executor, fqn, args.transition,
                                  max(args.spin_time, DEFAULT_SPIN_TIME))
            base, _, name = fqn.rpartition('/')
            ns = base or '/'
            kinds = (('Subscribers', node.get_subscriber_names_and_types_by_node),
                     ('Publishers', node.get_publisher_names_and_types_by_node),
                     ('Service Servers', node.get_service_names_and_types_by_node))
            lists = _settled_endpoints(executor, [lambda fn=fn: sorted(fn(name, ns))
                                                  for _, fn in kinds],
                                       max(args.spin_time, DEFAULT_SPIN_TIME))
            print(fqn)
            for (title, _), found in zip(kinds, lists, strict=True):
                print(f'  {title}:')
                for topic, types in found:
                    print(f'    {topic}: {", ".join(types)}')
            return 0
        finally:
            node.destroy_node()

    return run_tool('uav-node', body)
