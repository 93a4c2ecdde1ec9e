"""
``uav-topic``: list, echo, hz, info and pub, with the verbs and output of ``ros2 topic``.

Works against any ROS 2 graph on the domain: message classes are imported from the type names
the graph reports (:func:`uav_bringup.msgtypes.get_message_class`). There is no daemon, so each
command first waits for discovery (``--spin-time``: until the topic shows up, at most 5 s;
``list`` waits 2 s).
"""

import argparse
import math
import os
import sys
import time

from rclpy.clock import Clock, ClockType
from rclpy.node import Node
import yaml

from uav_bringup.cli_common import (
    ToolError,
    absolute_topic,
    is_hidden,
    make_executor,
    run_tool,
    spin_until,
)
from uav_bringup.msgtypes import (
    MessageTypeError,
    adapted_qos,
    describe_qos,
    dict_to_message,
    get_field,
    get_message_class,
    normalize_type_name,
    qos_profile,
    to_yaml,
)

PROG = 'uav-topic'
DEFAULT_SPIN_TIME = 5.0   # [s] longest wait for a topic to be discovered (ends when found)
LIST_SPIN_TIME = 2.0      # [s] discovery time of `list` (always waited in full)


def _node():
    return Node('uav_topic', enable_rosout=False, start_parameter_services=False)


def _wait_for_topic(node, executor, topic, timeout):
    """Spin until ``topic`` has a type in the graph; return its type names or raise."""
    found = {}

    def look():
        for name, types in node.get_topic_names_and_types():
            if name == topic:
                found['types'] = types
                return True
        return False

    if not spin_until(executor, look, timeout=timeout):
        raise ToolError(f'topic {topic!r} not found on ROS_DOMAIN_ID='
                        f'{os.environ.get("ROS_DOMAIN_ID", "0")} within '
                        f'{timeout:g} s (is anything publishing it?)')
    return found['types']


def _topic_class(node, executor, topic, type_name, timeout):
    if type_name is None:
        types = _wait_for_topic(node, executor, topic, timeout)
        type_name = types[0]
    try:
        return get_message_class(type_name)
    except MessageTypeError as err:
        raise ToolError(str(err)) from None


def _sub_qos(node, executor, topic, args, timeout):
    """QoS matching the publishers (ros2 topic rule), with the user's overrides."""
    infos = node.get_publishers_info_by_topic(topic)
    if not infos and args.qos_durability is None:
        spin_until(executor, lambda: bool(node.get_publishers_info_by_topic(topic)),
                   timeout=timeout)
        infos = node.get_publishers_info_by_topic(topic)
    return adapted_qos([i.qos_profile for i in infos], depth=args.qos_depth,
                       reliability=args.qos_reliability, durability=args.qos_durability)


# --- list ---------------------------------------------------------------------------------

def cmd_list(args):
    node = _node()
    executor = make_executor(node)
    spin_until(executor, lambda: False, timeout=args.spin_time)  # discovery, no daemon
    shown = []
    prefix = absolute_topic(args.namespace).rstrip('/') + '/' if args.namespace else '/'
    for name, types in sorted(node.get_topic_names_and_types()):
        if is_hidden(name) and not args.include_hidden_topics:
            continue
        if not name.startswith(prefix):
            continue
        shown.append((name, types))
    if args.by_namespace:
        # the namespaces of the graph's nodes (a fleet's vehicles); the rest is global
        spaces = sorted({ns.rstrip('/') for _n, ns in node.get_node_names_and_namespaces()
                         if ns not in ('', '/')}, key=len, reverse=True)
        groups = {}
        for name, types in shown:
            ns = next((sp for sp in spaces if name.startswith(sp + '/')), '')
            groups.setdefault(ns, []).append((name, types))
        for ns in sorted(groups, key=lambda g: (g == '', g)):
            print(ns or '(global)')
            for name, types in groups[ns]:
                print(f'  {name} [{", ".join(types)}]' if args.show_types else f'  {name}')
    else:
        for name, types in shown:
            print(f'{name} [{", ".join(types)}]' if args.show_types else name)
    if args.count_topics:
        print(len(shown))
    node.destroy_node()


# --- echo ---------------------------------------------------------------------------------

def cmd_echo(args):
    node = _node()
    executor = make_executor(node)
    topic = absolute_topic(args.topic)
    cls = _topic_class(node, executor, topic, args.type, args.spin_time)
    if args.field:
        # check the field names up front on an empty message, up to the first list index
        # (an empty message has no elements to index)
        head = []
        for part in args.field.split('.'):
            if part.isdigit():
                break
            head.append(part)
        try:
            get_field(cls(), '.'.join(head))
        except ValueError as err:
            raise ToolError(str(err)) from None
    qos = _sub_qos(node, executor, topic, args, args.spin_time)
    state = {'n': 0}

    def on_msg(msg):
        try:
            value = get_field(msg, args.field) if args.field else msg
        except ValueError as err:   # e.g. an index beyond this message's list
            print(f'uav-topic echo: {err}', file=sys.stderr, flush=True)
            return
        text = to_yaml(value, truncate_length=args.truncate_length)
        if text.endswith('\n...\n'):
            text = text[:-4]  # PyYAML's document end marker after a plain scalar
        sys.stdout.write(text + '---\n')
        sys.stdout.flush()
        state['n'] += 1

    node.create_subscription(cls, topic, on_msg, qos)
    limit = 1 if args.once else args.times
    spin_until(executor, lambda: limit is not None and state['n'] >= limit,
               timeout=args.timeout)
    node.destroy_node()
    if limit is not None and state['n'] < limit:
        raise ToolError(f'received {state["n"]} of {limit} message(s) on {topic} within '
                        f'{args.timeout:g} s')


# --- hz -----------------------------------------------------------------------------------

def rate_statistics(times):
    """
    Return (rate [Hz], min, max, std dev of the periods [s], n) of arrival times [s].

    The rate is the inverse of the mean period, as ``ros2 topic hz`` prints it.

    Raises
    ------
    ValueError
        Fewer than two times.

    """
    if len(times) < 2:
        raise ValueError(f'times needs at least 2 arrivals, got {len(times)}')
    periods = [b - a for a, b in zip(times[:-1], times[1:], strict=True)]
    mean = sum(periods) / len(periods)
    std = math.sqrt(sum((p - mean) ** 2 for p in periods) / len(periods))
    return (1.0 / mean if mean > 0 else math.inf), min(periods), max(periods), std, len(times)


def cmd_hz(args):
    node = _node()
    executor = make_executor(node)
    topic = absolute_topic(args.topic)
    cls = _topic_class(node, executor, topic, args.type, args.spin_time)
    qos = _sub_qos(node, executor, topic, args, args.spin_time)
    times = []

    def on_msg(_data):
        times.append(time.monotonic())
        del times[:-args.window]

    def report():
        if len(times) < 2:
            print('no new messages', flush=True)
            return
        rate, lo, hi, std, n = rate_statistics(times)
        print(f'average rate: {rate:.3f}\n\tmin: {lo:.3f}s max: {hi:.3f}s std dev: '
              f'{std:.5f}s window: {n}', flush=True)
        state['reports'] += 1

    state = {'reports': 0}
    node.create_subscription(cls, topic, on_msg, qos, raw=True)
    node.create_timer(1.0, report, clock=Clock(clock_type=ClockType.STEADY_TIME))
    spin_until(executor, lambda: args.count is not None and state['reports'] >= args.count,
               timeout=args.timeout)
    node.destroy_node()


# --- info ---------------------------------------------------------------------------------

def cmd_info(args):
    node = _node()
    executor = make_executor(node)
    topic = absolute_topic(args.topic)
    types = _wait_for_topic(node, executor, topic, args.spin_time)
    # endpoints may be discovered a little after the topic name
    spin_until(executor, lambda: False, timeout=min(0.3, args.spin_time))
    pubs = node.get_publishers_info_by_topic(topic)
    subs = node.get_subscriptions_info_by_topic(topic)
    print(f'Type: {", ".join(types)}')
    print(f'Publisher count: {len(pubs)}')
    print(f'Subscription count: {len(subs)}')
    for title, infos in (('Publishers', pubs), ('Subscriptions', subs)):
        print(f'{title}:')
        for i in infos:
            ns = i.node_namespace.rstrip('/')
            print(f'  - node: {ns}/{i.node_name}')
            print(f'    type: {i.topic_type}')
            print(f'    qos: {describe_qos(i.qos_profile)}')
    node.destroy_node()


# --- pub ----------------------------------------------------------------------------------

def cmd_pub(args):
    try:
        cls = get_message_class(normalize_type_name(args.type))
    except MessageTypeError as err:
        raise ToolError(str(err)) from None
    try:
        values = yaml.safe_load(args.values) if args.values else {}
    except yaml.YAMLError as err:
        raise ToolError(f'values are not YAML: {err}') from None
    msg = dict_to_message(cls, values)
    node = _node()
    executor = make_executor(node)
    topic = absolute_topic(args.topic)
    qos = qos_profile(args.qos_reliability or 'reliable', args.qos_durability or 'volatile',
                      args.qos_depth)
    pub = node.create_publisher(cls, topic, qos)
    times = 1 if args.once else args.times
    if args.wait_matching_subscriptions:
        n = args.wait_matching_subscriptions
        if not spin_until(executor, lambda: pub.get_subscription_count() >= n,
                          timeout=args.spin_time):
            print(f'{PROG} pub: warning: fewer than {n} subscriber(s) after '
                  f'{args.spin_time:g} s; publishing anyway', file=sys.stderr, flush=True)
    state = {'sent': 0}

    def tick():
        if times is not None and state['sent'] >= times:
            return
        pub.publish(msg)
        state['sent'] += 1
        if not args.quiet:
            print(f'publishing #{state["sent"]}: {to_yaml(msg).rstrip()}\n', flush=True)

    tick()
    node.create_timer(1.0 / args.rate, tick, clock=Clock(clock_type=ClockType.STEADY_TIME))
    spin_until(executor, lambda: times is not None and state['sent'] >= times)
    # let reliable subscribers take the last message before the publisher goes away
    spin_until(executor, lambda: False, timeout=args.keep_alive)
    node.destroy_node()


# --- argument parsing ---------------------------------------------------------------------

def _qos_args(p):
    p.add_argument('--qos-reliability', choices=('reliable', 'best_effort'), default=None,
                   help='override the reliability (default: match the publishers)')
    p.add_argument('--qos-durability', choices=('transient_local', 'volatile'), default=None,
                   help='override the durability (default: match the publishers)')
    p.add_argument('--qos-depth', type=int, default=10, help='queue depth (default 10)')


def _spin_arg(p, default=DEFAULT_SPIN_TIME):
    p.add_argument('--spin-time', type=float, default=default, metavar='S',
                   help=f'discovery wait [s] (default {default})')


def _subscription_args(p, timeout_help):
    """
    Add the options of a verb that subscribes until done: --timeout, the QoS, --spin-time.

    ``echo`` and ``hz`` read them alike (:func:`_sub_qos`, then :func:`spin_until` for at most
    ``--timeout``); ``timeout_help`` says what the timeout ends.

    """
    p.add_argument('--timeout', type=float, default=None, metavar='S', help=timeout_help)
    _qos_args(p)
    _spin_arg(p)


def _parser():
    p = argparse.ArgumentParser(prog=PROG, description='Inspect and publish ROS 2 topics '
                                '(the verbs of `ros2 topic`).')
    sub = p.add_subparsers(dest='verb', metavar='VERB', required=True)

    s = sub.add_parser('list', help='list the topics of the graph')
    s.add_argument('-t', '--show-types', action='store_true', help='print each type too')
    s.add_argument('-c', '--count-topics', action='store_true', help='print the count')
    s.add_argument('--include-hidden-topics', action='store_true')
    s.add_argument('--namespace', metavar='NS', default=None,
                   help='only the topics under this namespace (e.g. /uav1 of a fleet)')
    s.add_argument('--by-namespace', action='store_true',
                   help="group the topics by the namespaces of the graph's nodes (a fleet: "
                        'one group per vehicle, then the global topics)')
    _spin_arg(s, LIST_SPIN_TIME)
    s.set_defaults(func=cmd_list)

    s = sub.add_parser('echo', help='print messages as YAML',
                       description='Print each message as YAML followed by ---, like '
                       '`ros2 topic echo`.')
    s.add_argument('topic')
    s.add_argument('type', nargs='?', default=None, help='message type (default: from the '
                   'graph)')
    s.add_argument('--once', action='store_true', help='print one message and exit')
    s.add_argument('--times', type=int, default=None, metavar='N', help='exit after N')
    s.add_argument('--field', default=None, metavar='A.B', help='print only this field')
    s.add_argument('--truncate-length', type=int, default=None, metavar='N',
                   help='shorten arrays and strings longer than N')
    _subscription_args(s, 'give up after S seconds (exit 1 if fewer messages than asked)')
    s.set_defaults(func=cmd_echo)

    s = sub.add_parser('hz', help='print the publishing rate',
                       description='Print rate, min, max and std dev of the periods over the '
                       'last --window messages, every second.')
    s.add_argument('topic')
    s.add_argument('type', nargs='?', default=None)
    s.add_argument('-w', '--window', type=int, default=10000, help='messages (default 10000)')
    s.add_argument('--count', type=int, default=None, metavar='N',
                   help='exit after N reports')
    _subscription_args(s, 'exit after S seconds')
    s.set_defaults(func=cmd_hz)

    s = sub.add_parser('info', help='print type, publishers and subscribers with QoS')
    s.add_argument('topic')
    _spin_arg(s)
    s.set_defaults(func=cmd_info)

    s = sub.add_parser('pub', help='publish a message given as YAML',
                       description='Publish TYPE built from YAML on TOPIC, e.g. '
                       '`uav-topic pub goal_pose geometry_msgs/msg/PoseStamped '
                       '"{pose: {position: {x: 1.0}}}"`.')
    s.add_argument('topic')
    s.add_argument('type')
    s.add_argument('values', nargs='?', default='', help='YAML mapping of field values')
    s.add_argument('-1', '--once', action='store_true', help='publish once and exit')
    s.add_argument('-t', '--times', type=int, default=None, metavar='N',
                   help='publish N times and exit')
    s.add_argument('-r', '--rate', type=float, default=1.0, help='rate [Hz] (default 1)')
    s.add_argument('-w', '--wait-matching-subscriptions', type=int, default=None, metavar='N',
                   help='wait for N subscribers first (default 1 with --once/--times)')
    s.add_argument('--keep-alive', type=float, default=0.5, metavar='S',
                   help='stay S seconds after the last message (default 0.5)')
    s.add_argument('-q', '--quiet', action='store_true')
    _qos_args(s)
    _spin_arg(s)
    s.set_defaults(func=cmd_pub)
    return p


def main(argv=None):
    args = _parser().parse_args(argv)
    if args.verb == 'pub':
        if not args.rate > 0.0:
            print(f'{PROG}: error: --rate must be > 0, got {args.rate}', file=sys.stderr)
            return 1
        if args.wait_matching_subscriptions is None and (args.once or args.times):
            args.wait_matching_subscriptions = 1
    return run_tool(f'{PROG} {args.verb}', lambda: args.func(args))


if __name__ == '__main__':
    sys.exit(main())
