"""
``uav-bag``: record, play, inspect, repair and plot rosbag2 (v9, MCAP) bags.

The verbs and output follow ``ros2 bag`` (which cannot be installed here,
../shared/TOOLCHAIN.md); the files are written through ``rosbags`` and open in rosbags, in the
``mcap`` library's ROS 2 decoder, in Foxglove and in PlotJuggler. See docs/uav_bringup.md.

``info``, ``reindex`` and ``plot`` do not need rclpy; ``record`` and ``play`` do.
"""

import argparse
import sys

from uav_bringup.cli_common import ToolError, run_tool

PROG = 'uav-bag'


def _parser():
    p = argparse.ArgumentParser(prog=PROG, description='Record, play, inspect and plot '
                                'rosbag2 bags (format 9, MCAP storage).')
    sub = p.add_subparsers(dest='verb', metavar='VERB', required=True)

    r = sub.add_parser('record', help='record topics into a new bag',
                       description='Record topics into a new bag directory (rosbag2 v9 + MCAP). '
                       'SIGINT or SIGTERM finalizes the bag; after a SIGKILL run '
                       '`uav-bag reindex DIR` (at most the last --flush-interval is lost).')
    r.add_argument('topics', nargs='*', help='topics to record (relative names are resolved '
                   'in the root namespace)')
    r.add_argument('-a', '--all', action='store_true', help='record every topic (except '
                   'hidden ones) as it appears')
    r.add_argument('-o', '--output', default=None, help='bag directory to create (default: '
                   'rosbag2_YYYY_MM_DD-HH_MM_SS)')
    r.add_argument('--exclude', default=None, metavar='REGEX',
                   help='do not record topics matching this regular expression')
    r.add_argument('--include-hidden-topics', action='store_true',
                   help='with -a, also record hidden topics')
    r.add_argument('--use-sim-time', action='store_true', help='stamp messages with /clock')
    r.add_argument('--duration', type=float, default=None, metavar='S',
                   help='stop after S seconds of wall time')
    r.add_argument('--max-messages', type=int, default=None, metavar='N',
                   help='stop after N messages in total')
    r.add_argument('--flush-interval', type=float, default=1.0, metavar='S',
                   help='write the open chunk to disk every S seconds (default 1.0): what a '
                   'SIGKILL can lose')
    r.add_argument('--qos-depth', type=int, default=1000, metavar='N',
                   help='queue depth of the recording subscriptions (default 1000)')
    r.add_argument('--progress-period', type=float, default=1.0, metavar='S',
                   help='period of the progress line on stderr [s] (default 1.0)')
    r.add_argument('-q', '--quiet', action='store_true', help='no progress line')

    def on_a_bag(verb, **kwargs):
        """Add ``verb``, whose first argument is the directory of an existing bag."""
        parser = sub.add_parser(verb, **kwargs)
        parser.add_argument('bag', help='bag directory')
        return parser

    on_a_bag('info', help='print a bag summary (like ros2 bag info)',
             description='Print duration, start, end, message count and, per topic, type, '
             'count, serialization format and offered QoS.')

    pl = on_a_bag('play', help='republish a bag with its timing and QoS',
                  description='Republish the messages of a bag raw, with the original timing '
                  'and QoS; latched topics are re-offered transient-local.')
    pl.add_argument('-r', '--rate', type=float, default=1.0, help='speed factor (default 1.0)')
    pl.add_argument('--topics', nargs='+', default=(), help='play only these topics')
    pl.add_argument('-l', '--loop', action='store_true', help='play again at the end')
    pl.add_argument('--clock', action='store_true', help='publish /clock from the bag time')
    pl.add_argument('--clock-rate', type=float, default=40.0, metavar='HZ',
                    help='/clock rate with --clock [Hz] (default 40)')
    pl.add_argument('-d', '--delay', type=float, default=0.0, metavar='S',
                    help='wait S seconds before the first message')
    pl.add_argument('-q', '--quiet', action='store_true', help='no progress lines')

    on_a_bag('reindex', aliases=['repair'], help='rebuild a bag a crash left open',
             description='Rebuild metadata.yaml and the MCAP summary from the messages in the '
             '.mcap file(s), e.g. after the recorder was SIGKILLed.')

    g = on_a_bag('plot', help="draw the paper's figures 3-8 as PNG",
                 description="Draw the paper's figures 3-8 from a mission bag as six PNG files "
                 '(no ROS needed).')
    g.add_argument('-o', '--output', required=True, help='folder for the PNG files')
    g.add_argument('--safety-radius', type=float, default=5.0, metavar='M',
                   help='R_s added to the obstacle radius for the safety circle [m] '
                   '(default 5.0, the R_s of the simulator, planner and avoider)')
    g.add_argument('--zoom', type=float, default=80.0, metavar='M',
                   help='half width of the zoomed panel of figure 8 [m] (default 80)')
    g.add_argument('--dpi', type=int, default=120, help='PNG resolution (default 120)')
    return p


def _default_output():
    import time
    return time.strftime('rosbag2_%Y_%m_%d-%H_%M_%S')


def main(argv=None):
    args = _parser().parse_args(argv)
    if args.verb == 'record':
        from uav_bringup.bag_record import RecordOptions, record

        def body():
            opt = RecordOptions(
                output=args.output or _default_output(), topics=tuple(args.topics),
                all_topics=args.all, exclude=args.exclude,
                include_hidden=args.include_hidden_topics, use_sim_time=args.use_sim_time,
                duration=args.duration, max_messages=args.max_messages,
                flush_interval=args.flush_interval, depth=args.qos_depth, quiet=args.quiet,
                progress_period=args.progress_period)
            return record(opt)
        return run_tool(f'{PROG} record', body)
    if args.verb == 'play':
        from uav_bringup.bag_play import PlayOptions, play

        def body():
            return play(PlayOptions(bag=args.bag, rate=args.rate, topics=tuple(args.topics),
                                    loop=args.loop, clock=args.clock,
                                    clock_rate=args.clock_rate, delay=args.delay,
                                    quiet=args.quiet))
        return run_tool(f'{PROG} play', body)
    if args.verb == 'info':
        from uav_bringup.bag_info import format_summary, summarize

        def body():
            print(format_summary(summarize(args.bag)))
        return run_tool(f'{PROG} info', body, ros=False)
    if args.verb in ('reindex', 'repair'):
        from uav_bringup.bag_info import reindex

        def body():
            res = reindex(args.bag)
            tail = (' (no MCAP footer: the recorder did not close it; an incomplete last record '
                    'is dropped)') if res.truncated else ''
            print(f'reindexed {args.bag}: {res.message_count} messages from '
                  f'{", ".join(res.files_read)}{tail}')
            for topic, n in sorted(res.counts.items()):
                print(f'  {topic}: {n}')
        return run_tool(f'{PROG} reindex', body, ros=False)
    if args.verb == 'plot':
        from uav_bringup.bag_plot import plot_bag

        def body():
            files, _ = plot_bag(args.bag, args.output, safety_radius=args.safety_radius,
                                zoom=args.zoom, dpi=args.dpi)
            for path in files.values():
                print(path)
        return run_tool(f'{PROG} plot', body, ros=False)
    raise ToolError(f'unknown verb {args.verb!r}')  # argparse prevents this


if __name__ == '__main__':
    sys.exit(main())
