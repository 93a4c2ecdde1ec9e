"""
``uav-mission``'s process supervisor: run a mission, one process per node, report the result.

The command line is :mod:`uav_bringup.mission_cli`, what is heard is stored by
:class:`uav_bringup.watcher.Watcher`, the result table and JSON are :mod:`uav_bringup.report`.
Steps: validate the mission file (nothing starts on an error), pick a ROS_DOMAIN_ID, start every
node with :class:`uav_common.procs.Child` in an environment from
:func:`uav_common.ros_env.ros_environment` (loopback discovery unless ``--discovery-range``),
wait until each node is in the ROS graph, give the simulator its go on ``uav_sim/start``, watch
the mission status, the nodes and the signals, stop everything (SIGINT, wait, escalate; clean
/dev/shm), print the result table and write the result JSON. docs/uav_bringup.md documents
the command line, the mission file, the exit codes and the result keys.
"""

import datetime
import json
import math
import os
from pathlib import Path
import random
import re
import sys
import threading
import time

from uav_bringup import mission as mission_mod
from uav_bringup.mission import (
    node_overrides,
    node_parameters,
    overrides_yaml,
)
from uav_bringup.report import EXIT_CODES, result_table, write_result
from uav_bringup.terminal import PROGRESS_TTY_S
from uav_bringup.watcher import POLL_S, STOP, Watcher
from uav_common import topics
from uav_common.procs import Child, clean_orphan_shm, settle_orphan_shm
from uav_common.ros_env import (
    MAX_DOMAIN_ID,
    ros_environment,
)

CRASH_TAIL = 15          # log lines shown for a crashed node
DRAIN_S = 10.0           # [s] wall, longest wait for queued odometry after the mission end
BAG_CATCH_UP_S = 20.0    # [s] wall, longest wait at the end for the recorder to write every step
BAG_CATCH_UP_INTERRUPTED_S = 3.0   # [s] the same after Ctrl-C or SIGTERM


class Orchestrator:
    """One run of a mission (see the module docstring)."""

    def __init__(self, args, mission, term):
        self.args, self.mission, self.term = args, mission, term
        self.mode = args.mode or mission.scenario.mode
        stamp = datetime.datetime.now().strftime('%Y%m%d-%H%M%S-%f')
        self.run_dir = Path(args.log_dir) if args.log_dir else Path('runs') / stamp
        self.run_dir.mkdir(parents=True, exist_ok=True)
        (self.run_dir / 'logs').mkdir(exist_ok=True)
        (self.run_dir / 'params').mkdir(exist_ok=True)
        self.domain_id = mission_domain(args.domain_id, os.environ)
        self.env = ros_environment(domain_id=self.domain_id,
                                   discovery_range=args.discovery_range,
                                   log_dir=self.run_dir / 'ros_log')
        self.process = args.process or mission.process
        self.groups = dict(mission.process_groups(self.process))
        self.children = {}
        self.respawns = {}
        self.recorder = None
        self.viewer = None
        self.failed = None
        self.startup_failed = False
        self.bag_dir = None
        self.recorder_exit = None
        self.watcher = None
        self.bag_repair = None
        self.stopping = False
        self.bin = Path(sys.executable).parent
        self.lifecycle = None       # LifecycleManager, once the watcher is up
        self.brought_up = False     # every managed node was configured and activated
        self.lifecycle_end = None   # {fqn: state} after the way out

    # -- processes ------------------------------------------------------------------------

    def _exe(self, package, executable):
        exe = self.bin / executable
        if not exe.exists():
            # a colcon/ament install: <prefix>/lib/<package>/<executable> on AMENT_PREFIX_PATH
            prefixes = [Path(sys.prefix)] + [Path(p) for p in os.environ.get(
                'AMENT_PREFIX_PATH', '').split(os.pathsep) if p]
            for prefix in prefixes:
                alt = prefix / 'lib' / package / executable
                if alt.exists():
                    exe = alt
                    break
        return exe

    def _node_args(self, spec):
        """Return the ROS arguments of a node: its own, then the mission's overrides file."""
        extra = []
        values = node_overrides(self.mission, spec, self.mode)
        if spec.package in mission_mod.SCHEMAS:
            values['autostart'] = False         # a lifecycle node: uav-mission manages it
            values['heartbeat_timeout'] = self.mission.scenario.heartbeat_timeout
        if spec.name == self.mission.scenario.sim_node and not spec.vehicle and \
                self._recorder_reads_odometry():
            # the clock starts once the recorder reads every odometry: the bag has step 0
            from uav_bringup.cli_common import RECORDER_NODE
            values['start_readers'] = [RECORDER_NODE]
        if values:
            f = self.run_dir / 'params' / f'{spec.label}_mission.yaml'
            f.write_text(overrides_yaml(values))
            extra.append(f)
        return spec.ros_arguments(extra)

    def _recorded(self):
        """Return the predicate topic -> whether the mission's recording takes it."""
        from uav_bringup.cli_common import absolute_topic, records_topic

        rec = self.mission.recording
        chosen = tuple(absolute_topic(t) for t in rec.topics)
        exclude = re.compile(rec.exclude) if rec.exclude else None
        return lambda topic: records_topic(topic, chosen, not chosen, exclude)

    def _recorder_reads_odometry(self):
        """Say whether a recorder runs and records every vehicle's odometry topic."""
        odom = [t for t, (_, key) in self._flight_topics().items() if key == 'odom']
        return len(odom) == len(self.mission.namespaces)

    def _flight_topics(self):
        """
        Return {absolute topic: (vehicle namespace, watcher list)} of the counted streams.

        The flight's streams the watcher hears in full and the bag must hold in full: each
        vehicle's odometry (``odom``) and tracker errors (``errors``, the cross-track figures
        of ``uav-bag plot``'s metrics.json) that the recording takes; {} without a recorder.
        """
        if self.recorder is None:
            return {}
        wants = self._recorded()
        out = {}
        for ns in self.mission.namespaces:
            for key, name in (('odom', topics.ODOM), ('errors', topics.TRACKING_ERROR)):
                topic = f'{ns}/{name}' if ns else f'/{name}'
                if wants(topic):
                    out[topic] = (ns, key)
        return out

    def _flight_missing(self, watcher, written, counted=None):
        """Return {counted topic: messages the watcher heard beyond ``written`` [topic: n]}."""
        out = {}
        counted = self._flight_topics() if counted is None else counted
        for topic, (ns, key) in counted.items():
            heard = len(watcher.fleet[ns][key])
            if heard > written.get(topic, 0):
                out[topic] = heard - written.get(topic, 0)
        return out

    def _argv(self, label, resume=None):
        """
        Return the command line of a process: a node's, or uav-container with its spec.

        ``resume`` ({node label: parameters}, a respawn) adds each node's parameters that
        pick the mission up where it was, last on its line.
        """
        specs = self.groups[label]

        def args(spec):
            out = self._node_args(spec)
            values = (resume or {}).get(spec.label)
            if values:
                f = self.run_dir / 'params' / \
                    f'{spec.label}_resume{self.respawns.get(label, 0)}.yaml'
                f.write_text(overrides_yaml(values))
                out += ['--ros-args', '--params-file', str(f)]
            return out

        if self.process == 'per_node':
            spec = specs[0]
            return [str(self._exe(spec.package, spec.executable)), *args(spec)]
        f = self.run_dir / 'params' / f'container_{label}.json'
        f.write_text(json.dumps({'name': label, 'nodes': [
            {'label': n.label, 'package': n.package, 'executable': n.executable,
             'args': args(n)} for n in specs]}, indent=1))
        return [str(self._exe('uav_bringup', 'uav-container')), str(f)]

    def _start(self, label, resume=None):
        argv = self._argv(label, resume)
        child = Child(label, argv, env=self.env, echo=self.term.echo,
                      log_path=self.run_dir / 'logs' / f'{label}.log')
        self.children[label] = child
        what = '' if self.process == 'per_node' else \
            f' ({", ".join(n.label for n in self.groups[label])})'
        self.term.say(f'[uav-mission] started {label}{what} (pid {child.pid}): {" ".join(argv)}')
        return child

    def _start_recorder(self):
        rec = self.mission.recording
        if self.args.no_record or (not rec.enabled and not self.args.record):
            return None
        exe = self.bin / 'uav-bag'
        if not exe.exists():
            self.term.say('[uav-mission] warning: uav-bag is not installed; not recording')
            return None
        out = Path(self.args.record) if self.args.record else (
            Path(rec.dir) if rec.dir else self.run_dir / 'bag')
        argv = [str(exe), 'record', '-o', str(out)]
        argv += list(rec.topics) if rec.topics else ['-a']
        if rec.exclude:
            argv += ['--exclude', rec.exclude]
        self.bag_dir = out
        self.recorder = Child('uav_bag', argv, env=self.env, echo=self.term.echo,
                              log_path=self.run_dir / 'logs' / 'uav_bag.log')
        self.term.say(f'[uav-mission] started uav_bag (pid {self.recorder.pid}): '
                      f'{" ".join(argv)}')
        return self.recorder

    def _start_viewer(self):
        if self.args.view is None:
            return None
        exe = self.bin / 'uav-view'
        if not exe.exists():
            self.term.say('[uav-mission] warning: uav-view is not installed; no live view')
            return None
        argv = [str(exe), '--port', str(self.args.view)]
        self.viewer = Child('uav_view', argv, env=self.env, echo=self.term.echo,
                            log_path=self.run_dir / 'logs' / 'uav_view.log')
        self.term.say(f'[uav-mission] live view: ws://127.0.0.1:{self.args.view} (Foxglove: '
                      'Open connection > Foxglove WebSocket; layout '
                      'config/foxglove/paper_mission.json)')
        return self.viewer

    def stop_all(self):
        """SIGINT every child at once (each escalates on its own), the recorder last."""
        self.stopping = True
        threads = [threading.Thread(target=c.stop, daemon=True)
                   for c in self.children.values()]
        for t in threads:
            t.start()
        for t in threads:
            t.join(timeout=30.0)
        if self.recorder is not None:
            self.recorder_exit = self.recorder.stop(grace=10.0)
            self._finalize_bag()
        if self.viewer is not None:
            self.viewer.stop()
        clean_orphan_shm()

    def _finalize_bag(self):
        """
        Make sure the bag opens: reindex it when the recorder did not finish it.

        A recorder that was killed (or crashed) leaves its .mcap without a summary and no
        metadata.yaml; ``uav-bag reindex``'s function rebuilds both from the complete records,
        so the result never points at a bag ``uav-bag info`` cannot open.
        """
        bag = self.bag_dir
        if bag is None or not bag.is_dir():
            return
        if self.recorder_exit == 0 and (bag / 'metadata.yaml').is_file():
            return
        if not any(bag.glob('*.mcap')):
            return
        from uav_bringup.bag_info import BagError, reindex
        try:
            done = reindex(bag)
        except (BagError, OSError, ValueError) as exc:
            self.bag_repair = {'reindexed': False, 'error': str(exc)}
            self.term.say(f'[uav-mission] warning: the recorder exited with '
                          f'{self.recorder_exit} and its bag {bag} could not be reindexed: {exc}')
            return
        self.bag_repair = {'reindexed': True, 'messages': done.message_count,
                           'truncated': done.truncated}
        self.term.say(f'[uav-mission] the recorder exited with {self.recorder_exit}; bag {bag} '
                      f'reindexed ({done.message_count} messages'
                      f'{", the last record was cut" if done.truncated else ""})')

    def _wait_for_bag(self, watcher, outcome):
        """
        Hold the stop until the recorder has written every counted message the mission heard.

        The recorder is not in the lockstep and may lag (a busy machine; a CI run's bag missed
        51 steps): a reliable writer repairs what a reader missed only while it exists, so the
        nodes are stopped once the recorder's counts (COUNTS_TOPIC) reach the watcher's, or
        after BAG_CATCH_UP_S (BAG_CATCH_UP_INTERRUPTED_S after Ctrl-C) with a warning;
        ``bag_lost`` in the result says what the bag misses.
        """
        counted = self._flight_topics()
        if not counted:
            return
        limit = BAG_CATCH_UP_INTERRUPTED_S if outcome == 'interrupted' else BAG_CATCH_UP_S
        end = time.monotonic() + limit
        while self.recorder.poll() is None:
            behind = sum(self._flight_missing(watcher, watcher.recorder_counts or {},
                                              counted).values())
            if not behind:
                return
            if time.monotonic() > end:
                self.term.say(f'[uav-mission] warning: the recorder is still {behind} '
                              f'odometry/tracker messages behind after {limit:g} s; stopping '
                              'anyway')
                return
            self.term.progress(f'waiting for the recorder: {behind} odometry/tracker '
                               'messages to write')
            watcher.spin_once(0.05)

    def _bag_lost(self):
        """
        Return {counted topic: messages the bag misses} against what the watcher heard.

        The watcher's queues are deep and it is not in the lockstep, so it hears every step; a
        recorder that lagged further than the writers' history (``topics.WRITER_DEPTH``) lost
        the overwritten samples. The counted topics are :meth:`_flight_topics`' (odometry and
        tracker errors). Empty when the bag has them all (None when none is recorded).
        """
        if self.watcher is None or not self._flight_topics():
            return None
        from uav_bringup.bag_info import BagError, summarize
        try:
            counts = {t.name: t.count for t in summarize(self.bag_dir).topics}
        except (BagError, OSError, ValueError) as exc:
            self.term.say(f"[uav-mission] warning: cannot count the bag's messages: {exc}")
            return None
        lost = self._flight_missing(self.watcher, counts)
        for topic, missing in lost.items():
            self.term.say(f'[uav-mission] warning: the bag misses {missing} {topic} messages '
                          'the mission heard (its recorder lagged further than the writers '
                          'keep, or past their end)')
        return lost

    def _check_children(self):
        """Return a failure dict for a node that exited, after a respawn if allowed."""
        for name, child in list(self.children.items()):
            code = child.poll()
            if code is None:
                continue
            child.wait_for_line(lambda _line: False, 0.5)   # drain its last lines
            specs = self.groups[name]
            tail = child.tail(CRASH_TAIL)
            # a process is respawned when every node in it asks for it, at most as often as
            # the strictest of them allows
            limit = min(s.respawn_max for s in specs)
            if all(s.respawn for s in specs) and self.respawns.get(name, 0) < limit:
                self.respawns[name] = self.respawns.get(name, 0) + 1
                what = 'node' if self.process == 'per_node' else 'process'
                self.term.say(f'[uav-mission] {what} {name} exited with {code}; respawning '
                              f'({self.respawns[name]}/{limit})')
                child.stop()
                if self.watcher is not None:
                    # what the dead process sent last, before deciding how each node resumes:
                    # undrained, the watcher may not yet hold the odometry that says the
                    # flight has started, and every node would then start anew
                    self.watcher.drain()
                resume = {}
                for spec in specs:
                    values, note = self._resume_parameters(spec, specs)
                    if values:
                        resume[spec.label] = values
                    if note:
                        self.term.say(f'[uav-mission] {spec.label} resumes {note}')
                self._start(name, resume)
                if self.brought_up:         # configure and activate it again, now
                    refused = self._bring_up(specs)
                    if refused:
                        return refused
                continue
            return {'name': name, 'exit_code': code, 'last_lines': tail,
                    'nodes': [n.label for n in specs],
                    'log': str(self.run_dir / 'logs' / f'{name}.log')}
        rec = self.recorder
        if rec is not None and not self.stopping and rec.poll() is not None:
            # the recorder is supervised like a node: a mission whose bag stopped is failed
            from uav_bringup.cli_common import RECORDER_NODE
            rec.wait_for_line(lambda _line: False, 0.5)
            return {'name': 'uav_bag', 'exit_code': rec.poll(),
                    'last_lines': rec.tail(CRASH_TAIL), 'nodes': [RECORDER_NODE],
                    'log': str(self.run_dir / 'logs' / 'uav_bag.log')}
        return None

    def _resume_parameters(self, spec, together=()):
        """
        Return (parameters, note) a respawned node resumes the mission with (({}, '') if none).

        Only once the flight has started (before it, a new start is the resume):

        - the simulator: the clock must go on (the other nodes ignore a clock that goes back),
          so it starts at the step after the last odometry the orchestrator heard, every
          vehicle there, advanced one step along its heading at its speed;
        - the planner: no new first plan (the tracker and the avoider hold the path being
          flown; a first plan from the start would replace it); interrupts are planned as
          before. When its vehicle's tracker is respawned with it (``together``: one process
          holds them, ``per_vehicle`` or ``single``), the path died with them: it plans anew
          from the first odometry it takes to the goal, through the via poses of its plan
          still ahead of the vehicle (:func:`vias_ahead`);
        - the avoider: the turn sense of its last decision (``resume_sense``, from the
          ``turn_sense`` of the last status the orchestrator heard from it), so that the
          persistence of its bands decision holds over the restart; the path in force and
          the feed it takes again (its re-check works from them).

        What is not taken over (a gust's state, a lagging yaw rate, the minimum clearance so
        far, which the orchestrator keeps) is said in docs/uav_bringup.md.
        """
        m = self.mission
        if self.watcher is None:
            return {}, ''

        def heard():
            return {ns: self.watcher.fleet[ns]['odom'] for ns in m.namespaces}
        if not all(heard().values()):
            return {}, ''
        if spec.package == 'ph_planner':
            if not any(s.package == 'backstep_tracker' and s.vehicle == spec.vehicle
                       for s in together):
                return {'plan_on_start': False}, 'without a new first plan'
            row = heard().get(spec.namespace) or next(iter(heard().values()))
            x, y, yaw = row[-1][1:4]
            params = node_parameters(m, spec, self.mode)
            vias = vias_ahead(list(zip(params.get('via_x', []), params.get('via_y', []),
                                       params.get('via_yaw', []), strict=True)), (x, y, yaw))
            return ({'plan_on_start': True, 'start_from_odom': True,
                     'via_x': [v[0] for v in vias], 'via_y': [v[1] for v in vias],
                     'via_yaw': [v[2] for v in vias]},
                    f'with a new plan from where the vehicle is ({x:.1f}, {y:.1f}), '
                    f'{len(vias)} via pose(s) ahead')
        if spec.package == 'vo_avoider':
            sense = avoider_sense(self.watcher.avoider_last.get(spec.namespace))
            if not sense:
                return {}, ''
            return ({'resume_sense': sense},
                    f"turning {'anticlockwise' if sense > 0 else 'clockwise'} as before")
        if spec.label != m.scenario.sim_node:
            return {}, ''
        rows = heard()            # drained by the caller: the last odometry the simulator sent
        dt = float(node_parameters(m, spec, self.mode).get('dt', 0.02))
        last = max(r[-1][0] for r in rows.values())

        def ahead(row):
            _t, x, y, yaw, speed = row[:5]
            return x + speed * dt * math.cos(yaw), y + speed * dt * math.sin(yaw), yaw
        step = int(round(last / dt)) + 1
        out = {'start_step': step}
        poses = [ahead(rows[ns][-1]) for ns in m.namespaces]
        if m.vehicles:
            out['fleet.x0'] = [p[0] for p in poses]
            out['fleet.y0'] = [p[1] for p in poses]
            out['fleet.yaw0'] = [p[2] for p in poses]
        else:
            out['x0'], out['y0'], out['yaw0'] = poses[0]
        return out, f'at step {step} (t = {step * dt:.2f} s)'

    def _managed(self, specs=None):
        """Return the fully qualified names of the lifecycle nodes (of ``specs``; all)."""
        specs = self.mission.nodes if specs is None else specs
        return [n.fqn for n in specs if n.package in mission_mod.SCHEMAS]

    def _bring_up(self, specs=None):
        """
        Configure and activate the lifecycle nodes (of ``specs``; all): None, or the failure.

        The failure names the node, the transition and the node's reason (the line it logs
        when it refuses, e.g. ``configure failed: ... kappa_max out of range``).
        """
        fqns = self._managed(specs)
        if not fqns:
            return None
        refused = self.lifecycle.bring_up(fqns, self.mission.scenario.startup_timeout)
        if refused is None:
            return None
        fqn, transition, answer = refused
        label = next(n.label for n in self.mission.nodes if n.fqn == fqn)
        group = next(g for g, members in self.groups.items()
                     if any(n.fqn == fqn for n in members))
        child = self.children[group]
        name = fqn.rsplit('/', 1)[-1]
        mark = f'{transition} failed: '
        line = child.wait_for_line(lambda ln: mark in ln and name in ln, 1.0) \
            if answer is False else None
        reason = line.split(mark, 1)[1].strip() if line else (
            f'no answer to {transition} within {self.mission.scenario.startup_timeout} s'
            if answer is None else 'refused (no reason logged)')
        return {'name': label, 'exit_code': child.poll(), 'transition': transition,
                'reason': reason, 'node': fqn, 'last_lines': child.tail(CRASH_TAIL),
                'nodes': [n.label for n in self.groups[group]],
                'log': str(self.run_dir / 'logs' / f'{group}.log')}

    def _bring_down(self):
        """Deactivate and clean up every lifecycle node still alive (the way out)."""
        if self.lifecycle is None:
            return
        alive = [n for g, members in self.groups.items() for n in members
                 if g in self.children and self.children[g].poll() is None]
        fqns = self._managed(alive)
        if fqns:
            self.lifecycle_end = self.lifecycle.bring_down(fqns)

    def _report_failure(self, failure):
        if failure.get('transition'):
            self.term.say(f'[uav-mission] node {failure["node"]} refused the lifecycle '
                          f'transition {failure["transition"]}: {failure["reason"]}')
            return
        self.term.say(f'[uav-mission] node {failure["name"]} died (exit code '
                      f'{failure["exit_code"]}); its last log lines:')
        for line in failure['last_lines']:
            self.term.say(f'[uav-mission]   | {line}')

    # -- run ------------------------------------------------------------------------------

    def run(self):
        m = self.mission
        sim = m.node(m.scenario.sim_node)
        sim_params = node_parameters(m, sim, self.mode)
        default = mission_mod.schema_default   # the nodes' own defaults, not numbers here
        goal = (float(sim_params.get('goal_x', default('uav_sim', 'goal_x'))),
                float(sim_params.get('goal_y', default('uav_sim', 'goal_y'))))
        planner = [n for n in m.nodes if n.package == 'ph_planner']
        pp = node_parameters(m, planner[0]) if planner else {}
        goal3 = (float(pp.get('goal_x', goal[0])), float(pp.get('goal_y', goal[1])),
                 float(pp.get('goal_yaw', default('ph_planner', 'goal_yaw'))))
        for k, v in self.env.items():
            if k.startswith('ROS_') or k == 'PYTHONUNBUFFERED':
                os.environ[k] = v
        self.term.say(f'[uav-mission] mission {m.name} ({m.path}), mode {self.mode}, '
                      f'ROS_DOMAIN_ID={self.domain_id}, discovery {self.args.discovery_range}, '
                      f'run folder {self.run_dir}')
        watcher = Watcher(goal3, m.namespaces, m.reference)
        self.watcher = watcher
        from uav_bringup.lifecycle import LifecycleManager
        self.lifecycle = LifecycleManager(watcher.node, watcher.spin_once)
        t0 = time.monotonic()
        outcome, reason = None, ''
        try:
            self._start_recorder()
            self._start_viewer()
            for label in self.groups:
                self._start(label)
            outcome, reason = self._startup(watcher, t0)
            if outcome is None:
                outcome, reason = self._supervise(watcher)
        except KeyboardInterrupt:
            outcome, reason = 'interrupted', STOP.reason or 'Ctrl-C'
        finally:
            watcher.raise_on_stop = False     # a second signal must not cut the way out short
            self.term.done()
            self.term.say(f'[uav-mission] stopping ({reason or outcome})')
            try:
                for _ in range(5):
                    watcher.spin_once(0.01)   # take what is already queued
            except Exception:  # noqa: BLE001 - shutting down anyway
                pass
            try:
                self._wait_for_bag(watcher, outcome)
            except Exception as err:  # noqa: BLE001 - the way out goes on
                self.term.say(f'[uav-mission] warning: waiting for the recorder: {err}')
            try:
                self._bring_down()
            except Exception as err:  # noqa: BLE001 - the processes are stopped anyway
                self.term.say(f'[uav-mission] warning: lifecycle shutdown: {err}')
            self.stop_all()
            res = watcher.result()
            watcher.close()
            # the segments the children shared with the watcher's participant are unmapped
            # only now (a normal mission left 2-6 fastrtps_port* files in /dev/shm); the port
            # files of a node that died are spared at first for their age (the others wrote to
            # them until they stopped): settle cleans them once they are old enough
            settle_orphan_shm()
        res = self._finish(res, outcome, reason, time.monotonic() - t0)
        return res['exit_code']

    def _startup(self, watcher, t0):
        m = self.mission
        want = {n.fqn for n in m.nodes}
        deadline = t0 + m.scenario.startup_timeout
        while True:
            watcher.spin_once(0.05)
            fail = self._check_children()
            if fail:
                self.failed = fail
                self._report_failure(fail)
                return 'node_failed', f'{fail["name"]} died during start-up'
            missing = want - watcher.visible_nodes()
            if not missing:
                break
            if time.monotonic() > deadline:
                self.startup_failed = True
                return 'node_failed', (f'nodes not in the ROS graph after '
                                       f'{m.scenario.startup_timeout} s: {sorted(missing)}')
            self.term.progress(f'waiting for nodes: {", ".join(sorted(missing))}')
        seen = watcher.visible_node_list()
        # another mission on this domain shows our node names twice; other nodes (a user's
        # uav-topic processes, all named uav_topic) are no conflict
        twice = sorted(n for n in want | {'/uav_mission'} if seen.count(n) > 1)
        if twice:
            self.startup_failed = True
            return 'node_failed', (f'another ROS graph shares ROS_DOMAIN_ID={self.domain_id} '
                                   f'(nodes seen twice: {twice}); use another --domain-id')
        refused = self._bring_up()
        if refused:
            self.failed = refused
            self._report_failure(refused)
            return 'node_failed', (f'{refused["node"]} refused {refused["transition"]}: '
                                   f'{refused["reason"]}')
        self.brought_up = True
        self._wait_for_recorder(watcher, deadline)
        self.term.say(f'[uav-mission] all {len(want)} nodes are up and active after '
                      f'{time.monotonic() - t0:.1f} s; starting the clock')
        watcher.send_start()
        return None, ''

    def _wait_for_recorder(self, watcher, deadline):
        """
        Hold the start until the recorder subscribes to every topic it records.

        Every topic with a publisher, so the bag holds the flight from its first step (a busy
        machine discovers late: 14 of 703 odometry messages were once missing). Past the
        start-up deadline the mission starts anyway, with a warning naming the topics.
        """
        if self.recorder is None:
            return
        wants = self._recorded()
        missing = watcher.unrecorded_topics(wants)
        while missing and time.monotonic() < deadline:
            if self.recorder.poll() is not None:
                return           # the recorder died: supervision reports it
            self.term.progress(f'waiting for the recorder: {", ".join(missing[:4])}'
                               + (' ...' if len(missing) > 4 else ''))
            watcher.spin_once(0.05)
            missing = watcher.unrecorded_topics(wants)
        if missing:
            self.term.say(f'[uav-mission] warning: the recorder has not subscribed to '
                          f'{missing} yet; their first messages may be missing from the bag')

    def _supervise(self, watcher):
        m = self.mission
        deadline = time.monotonic() + m.scenario.wall_timeout
        last = 0.0
        while True:
            watcher.spin_once(POLL_S)
            fail = self._check_children()
            if fail:
                self.failed = fail
                self.term.done()
                self._report_failure(fail)
                if fail.get('transition'):     # a respawned node that refused to come back
                    return 'node_failed', (f'{fail["node"]} refused {fail["transition"]} '
                                           f'after its respawn: {fail["reason"]}')
                return 'node_failed', f'{fail["name"]} died'
            if watcher.finished():
                # Take the backlog: every odometry up to the final step (0..step) is on its way.
                try:
                    final = int(watcher.status.get('step', '0')) + 1
                except ValueError:
                    final = 0
                drain = time.monotonic() + DRAIN_S
                while len(watcher.stamps) < final and time.monotonic() < drain:
                    watcher.spin_once(0.01)
                for _ in range(10):
                    watcher.spin_once(0.005)
                return watcher.status['outcome'], 'mission ended'
            if time.monotonic() > deadline:
                return 'timeout', f'wall timeout {m.scenario.wall_timeout} s'
            now = time.monotonic()
            if now - last >= PROGRESS_TTY_S:
                last = now
                if not watcher.odom:
                    self.term.progress('waiting for the clock to start')
                else:
                    self.term.progress(
                        f't = {watcher.sim_time():7.2f} s  goal {watcher.goal_distance():7.1f} m'
                        f'  closest obstacle {watcher.closest:7.1f} m  '
                        f'{watcher.real_time_factor():5.1f}x real time')

    def _finish(self, res, outcome, reason, wall):
        if outcome in ('node_failed', 'interrupted', 'timeout') or res['outcome'] == 'running':
            res['outcome'] = outcome
        res['reason'] = reason
        res['startup_failed'] = self.startup_failed
        res['failed_node'] = self.failed
        res['lifecycle'] = {'managed': self._managed(), 'active_at_start': self.brought_up,
                            'at_end': self.lifecycle_end}
        res['respawns'] = dict(self.respawns)
        res['mission'] = str(self.mission.path)
        res['mode'] = self.mode
        res['process'] = self.process
        res['processes'] = {label: [n.label for n in specs]
                            for label, specs in self.groups.items()}
        res['domain_id'] = self.domain_id
        res['run_dir'] = str(self.run_dir)
        res['logs'] = {n: str(self.run_dir / 'logs' / f'{n}.log') for n in self.children}
        res['pids'] = {n: int(c.pid) for n, c in self.children.items()}
        for name, child in (('uav_bag', self.recorder), ('uav_view', self.viewer)):
            if child is not None:
                res['pids'][name] = int(child.pid)
        res['bag'] = str(self.bag_dir) if self.recorder is not None else None
        res['bag_repair'] = self.bag_repair
        res['bag_lost'] = self._bag_lost()
        res['wall_time_s'] = wall
        code = EXIT_CODES['startup_failed'] if res['startup_failed'] else \
            EXIT_CODES.get(res['outcome'], EXIT_CODES['node_failed'])
        res['exit_code'] = code
        path = Path(self.args.result) if self.args.result else (
            Path(self.mission.result) if self.mission.result else self.run_dir / 'result.json')
        write_result(path, res)
        self.term.say('[uav-mission] result:\n' + result_table(res))
        self.term.say(f'[uav-mission] result JSON {path}; node logs {self.run_dir / "logs"}; '
                      f'exit code {code}')
        return res


def avoider_sense(status):
    """
    Return the turn sense (-1, 0 or +1) an avoider's status values report, 0 when unknown.

    ``status`` is the dict of one ``vo_avoider/status`` message's values (or None); a value
    that is missing or not one of the three is read as 0 (no persistence), never an error.
    """
    try:
        sense = int((status or {}).get('turn_sense', 0))
    except (TypeError, ValueError):
        return 0
    return sense if sense in (-1, 1) else 0


def vias_ahead(vias, pose):
    """
    Return the via poses (x, y, heading) still ahead of a vehicle at ``pose`` (x, y, course).

    Ahead: in front of the line through the vehicle across its course, and the ones after
    the first such via in the route's order (a route does not come back to a via it left).
    """
    x, y, yaw = (float(v) for v in pose)
    c, s = math.cos(yaw), math.sin(yaw)
    for i, (vx, vy, _h) in enumerate(vias):
        if (float(vx) - x) * c + (float(vy) - y) * s > 0.0:
            return [tuple(float(u) for u in v) for v in vias[i:]]
    return []


def mission_domain(option, environ):
    """
    Return the ROS_DOMAIN_ID of a run: ``--domain-id``, else the environment's, else random.

    A random id in [10, 99] (printed by the run) keeps two runs started from shells without
    ROS_DOMAIN_ID apart; a shell that sets it gets its own domain, so its ``uav-topic`` and
    ``uav-param`` see the mission without options.

    Raises
    ------
    ValueError
        The option or the environment's value is not an integer in [0, 101].

    """
    if option is not None:
        if not 0 <= int(option) <= MAX_DOMAIN_ID:
            raise ValueError(f'--domain-id {option} is outside [0, {MAX_DOMAIN_ID}]')
        return int(option)
    text = environ.get('ROS_DOMAIN_ID', '').strip()
    if not text:
        return random.SystemRandom().randint(10, 99)
    try:
        value = int(text)
    except ValueError:
        value = -1
    if not 0 <= value <= MAX_DOMAIN_ID:
        raise ValueError(f'ROS_DOMAIN_ID={text[:40]!r} in the environment is not an integer in '
                         f'[0, {MAX_DOMAIN_ID}]; unset it or pass --domain-id')
    return value


def main(argv=None):
    """
    Run ``uav-mission``: :func:`uav_bringup.mission_cli.main`.

    Kept for environments whose ``uav-mission`` script was installed before the command line
    moved to :mod:`uav_bringup.mission_cli`.
    """
    from uav_bringup.mission_cli import main as cli_main
    return cli_main(argv)
