"""
Mission files of ``uav-mission``: schema, validation and the command lines they give.

Pure (stdlib, PyYAML and the packages' pure parameter schemas): everything a mission file can get
wrong is found here, before any process starts. Every error names the file, the key and the
value. The format is documented in docs/uav_bringup.md (uav-mission); in short::

    name: paper_section5
    nodes:                        # node name -> how to start it
      uav_sim:
        package: uav_sim
        executable: uav_sim_node
        params: [paper/uav_sim.yaml]   # ROS params files, relative to the mission file
        parameters: {seed: 3}          # optional inline values (win over the files)
        remaps: {uav/odom: odom}       # -r from:=to
        namespace: ''                  # -r __ns:=/ns
        respawn: false
        args: []                       # extra program arguments, before --ros-args
    scenario: {mode: lockstep, timeout: 60.0, seed: 0, obstacles: {x: [...], ...}}
    recording: {enabled: true, dir: null, topics: [], exclude: null}
    result: null
    vehicles:                     # optional: a fleet (docs/uav_bringup.md, fleet missions)
      - {name: uav1, start: [x, y, yaw], goal: [x, y, yaw], speed: 40,
         parameters: {ph_planner: {...}}}

A fleet mission runs the simulator node once (it simulates every vehicle) and every other node
once per vehicle, under the vehicle's namespace ``/<name>``, with its start, goal and speed set
and the global ``/obstacles`` feed remapped in. With ``scenario.fleet_plan`` (the default) the
vehicles' first paths come from :func:`ph_planner.fleet.plan_fleet` (constraint 2 at planning
time): its via poses go to each planner, which builds the same path with the same config.
"""

from dataclasses import dataclass, field, fields, replace
import importlib
import importlib.metadata
import math
from pathlib import Path
import re

import yaml

from uav_common import facts as mission_facts
from uav_common import topics
from uav_common.facts import FACTS, renamed_hint
from uav_common.schema import check as check_field
from uav_common.yamlsafe import YamlFileError, load_file

MODES = ('lockstep', 'realtime')
#: Keys of a node entry and of the sections; anything else is a typo and an error.
NODE_KEYS = {'package', 'executable', 'params', 'parameters', 'remaps', 'namespace', 'respawn',
             'respawn_max', 'args', 'enabled'}
SCENARIO_KEYS = {'mode', 'timeout', 'wall_timeout', 'startup_timeout', 'heartbeat_timeout',
                 'seed', 'obstacles', 'sim_node', 'lockstep_timeout', 'paper_scenario',
                 'fleet_plan', 'traffic'}
VEHICLE_KEYS = {'name', 'start', 'goal', 'speed', 'parameters'}
#: Margin [m] beyond 2 R_s that the fleet plan of a mission aims at (ph_planner.fleet); with
#: traffic the avoider's clearance_margin is added, so that a plan the avoiders fly does not
#: look like a conflict to them.
FLEET_PLAN_MARGIN = 1.0
#: Packages whose ``safety_radius`` R_s the paper scenario sets (one R_s for the whole stack).
SAFETY_RADIUS_PACKAGES = ('uav_sim', 'ph_planner', 'vo_avoider')
RECORDING_KEYS = {'enabled', 'dir', 'topics', 'exclude'}
TOP_KEYS = {'name', 'description', 'nodes', 'scenario', 'recording', 'result', 'vehicles',
            'process', 'facts', 'reference'}
#: What a mission's ``reference`` may hold: a published decision it is compared with.
REFERENCE_KEYS = {'source', 'interrupt_point', 'turn_angle_deg'}
#: How nodes map to processes: one each (default), the simulator alone and one per vehicle,
#: or all in one (uav-container).
PROCESS_MODES = ('per_node', 'per_vehicle', 'single')
OBSTACLE_KEYS = ('x', 'y', 'vx', 'vy', 'radius', 'waypoints')
#: package -> (module, class) of its pure parameter schema; used to check values before start.
SCHEMAS = {'uav_sim': ('uav_sim.config', 'SimConfig'),
           'backstep_tracker': ('backstep_tracker.config', 'TrackerConfig'),
           'ph_planner': ('ph_planner.config', 'PlannerConfig'),
           'vo_avoider': ('vo_avoider.config', 'AvoiderConfig')}
#: Parameters every node of the stack has, besides its schema (``autostart``: the lifecycle
#: nodes', uav_common.managed_ros; uav-mission sets it false and manages them).
COMMON_PARAMETERS = {'use_sim_time', 'autostart', 'heartbeat_timeout'}
#: Planning parameters the planner and the avoider must share (ph_planner.replan.PlanningConfig).
SHARED_PLANNING = ('kappa_max', 'objective', 'eps_min_ratio', 'eps_max_ratio', 'g2_replan',
                   'kappa_rate_max', 'g2_join_cost', 'bound_segment_rates', 'safety_radius')
_NAME = re.compile(r'^[A-Za-z][A-Za-z0-9_]*$')
_NAMESPACE = re.compile(r'^(/[A-Za-z][A-Za-z0-9_]*)*$')
_TOPIC = re.compile(r'^~?/?[A-Za-z_][A-Za-z0-9_/]*$')


class MissionError(ValueError):
    """A mission file or one of its params files is wrong; the message says where and why."""


@dataclass(frozen=True)
class NodeSpec:
    """
    One node of a mission: what to run and with which ROS arguments.

    Attributes
    ----------
    name : str
        Node name (``-r __node:=name``), also the label of its log lines.
    package, executable : str
        Console script ``executable`` of the distribution ``package``.
    params : tuple of Path
        ROS params files, absolute, in the order given (later files win).
    parameters : dict
        Inline parameter values, applied after the files.
    remaps : tuple of (str, str)
        Topic remappings ``from:=to``.
    namespace : str
        '' or an absolute namespace.
    respawn : bool
        Restart the node when it dies (at most ``respawn_max`` times).
    respawn_max : int
        Restarts allowed.
    args : tuple of str
        Extra program arguments, placed before ``--ros-args``.

    """

    name: str
    package: str
    executable: str
    params: tuple = ()
    parameters: dict = field(default_factory=dict)
    remaps: tuple = ()
    namespace: str = ''
    respawn: bool = False
    respawn_max: int = 3
    args: tuple = ()
    vehicle: str = ''

    @property
    def label(self):
        """Unique label of the node in a mission: its name, prefixed ``vehicle.`` in a fleet."""
        return f'{self.vehicle}.{self.name}' if self.vehicle else self.name

    @property
    def fqn(self):
        """Fully qualified node name, as the ROS graph shows it."""
        return f'{self.namespace}/{self.name}' if self.namespace else f'/{self.name}'

    def ros_arguments(self, extra_params_files=()):
        """Return the argument list after the executable: args, then ``--ros-args ...``."""
        out = [*self.args, '--ros-args', '-r', f'__node:={self.name}']
        if self.namespace:
            out += ['-r', f'__ns:={self.namespace}']
        for path in (*self.params, *extra_params_files):
            out += ['--params-file', str(path)]
        for src, dst in self.remaps:
            out += ['-r', f'{src}:={dst}']
        return out


@dataclass(frozen=True)
class Scenario:
    """
    Scenario settings that the orchestrator applies to the simulator node.

    Attributes
    ----------
    mode : str
        'lockstep' or 'realtime'.
    timeout : float or None
        Mission timeout, simulated time [s]; None keeps the sim's params file.
    wall_timeout : float
        The orchestrator gives up after this wall time [s].
    startup_timeout : float
        Wall time [s] allowed for every node to appear in the graph.
    heartbeat_timeout : float
        A node hearing no heartbeat of uav-mission for this wall time [s] shuts down (the
        bond: a frozen or lost orchestrator leaves no node behind); 0 turns it off.
    seed : int or None
        Seed of the simulator's random streams; None keeps the params file.
    obstacles : dict
        Overrides of ``obstacles.x`` etc. of the simulator (lists of floats).
    sim_node : str
        Name of the simulator node in ``nodes``.
    lockstep_timeout : float or None
        Override of the simulator's lockstep_timeout [s].

    """

    mode: str = 'lockstep'
    timeout: float = None
    wall_timeout: float = 600.0
    startup_timeout: float = 60.0
    heartbeat_timeout: float = 10.0
    seed: int = None
    obstacles: dict = field(default_factory=dict)
    sim_node: str = 'uav_sim'
    lockstep_timeout: float = None
    fleet_plan: bool = True
    traffic: bool = False

    def sim_parameters(self, mode=None):
        """Return the simulator parameters this scenario sets (ROS names)."""
        out = {'mode': mode or self.mode}
        if self.timeout is not None:
            out['timeout'] = self.timeout
        if self.seed is not None:
            out['seed'] = self.seed
        if self.lockstep_timeout is not None:
            out['lockstep_timeout'] = self.lockstep_timeout
        for key, values in self.obstacles.items():
            out[f'obstacles.{key}'] = list(values)
        return out


@dataclass(frozen=True)
class Recording:
    """Bag recording: on or off, folder (None: ``<run dir>/bag``), topics (empty: all)."""

    enabled: bool = True
    dir: str = None
    topics: tuple = ()
    exclude: str = None


@dataclass(frozen=True)
class Mission:
    """A validated mission file."""

    path: Path
    name: str
    nodes: tuple
    scenario: Scenario
    recording: Recording
    result: str = None
    description: str = ''
    vehicles: tuple = ()
    fleet: object = None
    process: str = 'per_node'
    facts: Path = None
    reference: dict = field(default_factory=dict)

    def process_groups(self, process=None):
        """
        Return [(label, [NodeSpec, ...])]: the processes of this mission and their nodes.

        ``per_node``: one process per node, labelled like the node. ``single``: one process
        ``container``. ``per_vehicle``: the simulator alone, then one process per vehicle
        (labelled with its name; ``vehicle`` for a single-vehicle mission).
        """
        process = process or self.process
        if process == 'per_node':
            return [(n.label, [n]) for n in self.nodes]
        if process == 'single':
            return [('container', list(self.nodes))]
        groups = {}
        for n in self.nodes:
            key = n.label if n.name == self.scenario.sim_node and not n.vehicle else (
                n.vehicle or 'vehicle')
            groups.setdefault(key, []).append(n)
        return list(groups.items())

    def node(self, label):
        """Return the node spec of this label (:attr:`NodeSpec.label`)."""
        for spec in self.nodes:
            if spec.label == label:
                return spec
        raise KeyError(label)

    @property
    def namespaces(self):
        """Vehicle namespaces ('/uav1', ...), or ('',) for a single-vehicle mission."""
        return tuple(f'/{v.name}' for v in self.vehicles) or ('',)


def _err(path, key, value, why):
    return MissionError(f'{path}: {key} = {value!r}: {why}')


def _expect(cond, path, key, value, why):
    if not cond:
        raise _err(path, key, value, why)


def known_executables(packages):
    """
    Return {package: set of console scripts} of the installed distributions named.

    A package that is not installed maps to an empty set.

    """
    out = {}
    for pkg in packages:
        try:
            eps = importlib.metadata.distribution(pkg).entry_points
        except importlib.metadata.PackageNotFoundError:
            out[pkg] = set()
            continue
        out[pkg] = {ep.name for ep in eps if ep.group == 'console_scripts'}
    return out


def load_yaml(path, what='file'):
    """
    Read a YAML file with size, depth and alias limits (:mod:`uav_common.yamlsafe`).

    A missing, unreadable, non-UTF-8, unbounded or unparsable file is a :class:`MissionError`
    naming it.

    """
    try:
        return load_file(path, what)
    except YamlFileError as err:
        raise MissionError(str(err)) from None


def read_params_file(path, node_fqn):
    """
    Return the parameters a ROS params file gives the node ``node_fqn`` (flattened, dotted).

    Sections that apply: ``/**``, the node's name, its fully qualified name and ``/ns/**``.

    Raises
    ------
    MissionError
        Missing file, bad YAML, no ``ros__parameters``, or no section for the node.

    """
    data = load_yaml(path, 'params file')
    _expect(isinstance(data, dict) and data, path, '<top level>', data,
            'a ROS params file maps node names (or /**) to {ros__parameters: {...}}')
    name = node_fqn.rsplit('/', 1)[-1]
    ns = node_fqn.rsplit('/', 1)[0]
    matches = {'/**', name, node_fqn, node_fqn.lstrip('/'), f'{ns}/**'}
    out, found = {}, False
    for key, section in data.items():
        _expect(isinstance(section, dict) and 'ros__parameters' in section, path, key,
                section, 'each section needs a ros__parameters mapping')
        params = section['ros__parameters']
        _expect(isinstance(params, dict), path, f'{key}.ros__parameters', params,
                'must be a mapping of parameter names to values')
        if str(key) in matches:
            found = True
            out.update(_flatten(params))
    if not found:
        raise MissionError(f'{path}: no section for node {node_fqn!r} (sections: '
                           f'{sorted(map(str, data))}; use /** or the node name)')
    return out


def _flatten(params, prefix=''):
    out = {}
    for key, value in params.items():
        name = f'{prefix}{key}'
        if isinstance(value, dict):
            out.update(_flatten(value, name + '.'))
        else:
            out[name] = value
    return out


def _schema(package):
    """Return the pure parameter schema class of a package, or None if it has none here."""
    if package not in SCHEMAS:
        return None
    module, cls = SCHEMAS[package]
    try:
        return getattr(importlib.import_module(module), cls)
    except (ImportError, AttributeError):
        return None


def _parameter_names(schema):
    names = {f.name for f in fields(schema)}
    ros_name = getattr(importlib.import_module(schema.__module__), 'ros_name', None)
    if ros_name is not None:
        names |= {ros_name(n) for n in names}
    return names | COMMON_PARAMETERS


def check_parameters(package, values, where, partial=False, explicit=False):
    """
    Check parameter values against the package's schema; raise MissionError naming ``where``.

    Unknown names are errors (a typo would otherwise be ignored silently by the node), except
    a mission fact the package does not read (uav_common.facts; the node ignores it too, as a
    ``/**`` parameter), unless ``explicit`` (values written for this node alone: a node's or a
    vehicle's inline ``parameters``). ``partial`` checks each value alone (one params file or
    the inline values: the rules between parameters, such as kappa_max cruise_speed <=
    yaw_rate_limit, are checked on the merged parameters, where every value is known).
    Packages without a schema here are not checked.

    """
    schema = _schema(package)
    if schema is None:
        return
    known = _parameter_names(schema)
    values = {k: v for k, v in values.items() if k in known or k not in FACTS or explicit}
    for key, value in values.items():
        if key not in known:
            raise MissionError(f'{where}: parameter {key} = {value!r}: not a parameter of '
                               f'{package}{renamed_hint(key)} (known: '
                               f'{", ".join(sorted(known))})')
    mine = {k: v for k, v in values.items() if k not in COMMON_PARAMETERS}
    try:
        if partial:
            _check_each(schema, mine)
        else:
            schema().updated(mine)
    except (TypeError, ValueError) as err:
        raise MissionError(f'{where}: {err}') from None


def _check_each(schema, values):
    """Check each value against its own field of ``schema`` (ranges, kinds), not together."""
    ros_name = getattr(importlib.import_module(schema.__module__), 'ros_name', None)
    by_name = {}
    for f in fields(schema):
        by_name[f.name] = f
        if ros_name is not None:
            by_name[ros_name(f.name)] = f
    for key, value in values.items():
        f = by_name.get(key)
        if f is not None and f.metadata.get('kind'):
            check_field(f, value, key)


def _str_list(value, path, key):
    if value is None:
        return ()
    if isinstance(value, str):
        return (value,)
    _expect(isinstance(value, list) and all(isinstance(v, str) for v in value), path, key,
            value, 'must be a string or a list of strings')
    return tuple(value)


def _number(value, path, key, lo, hi, integer=False):
    ok = isinstance(value, int) if integer else isinstance(value, (int, float))
    _expect(ok and not isinstance(value, bool) and math.isfinite(value) and lo <= value <= hi,
            path, key, value, f'must be {"an integer" if integer else "a number"} in '
                              f'[{lo}, {hi}]')
    return int(value) if integer else float(value)


def _bool(value, path, key):
    _expect(isinstance(value, bool), path, key, value, 'must be true or false')
    return value


def _unknown_keys(data, allowed, path, where):
    for key in data:
        if key not in allowed:
            raise _err(path, f'{where}{key}', data[key],
                       f'unknown key (allowed: {", ".join(sorted(allowed))})')


def _node(name, data, path, base, known):
    where = f'nodes.{name}'
    _expect(isinstance(name, str) and _NAME.match(name), path, 'nodes', name,
            'a node name is letters, digits and _, starting with a letter')
    _expect(isinstance(data, dict), path, where, data, 'must be a mapping')
    _unknown_keys(data, NODE_KEYS, path, where + '.')
    for key in ('package', 'executable'):
        _expect(isinstance(data.get(key), str) and data.get(key), path, f'{where}.{key}',
                data.get(key), 'required, a non-empty string')
    package, executable = data['package'], data['executable']
    if known is not None:
        _expect(package in known and known[package], path, f'{where}.package', package,
                'unknown package: not installed (known: '
                f'{", ".join(sorted(p for p, e in known.items() if e))})')
        _expect(executable in known[package], path, f'{where}.executable', executable,
                f'unknown executable of {package} (known: {", ".join(sorted(known[package]))})')
    params = []
    for i, rel in enumerate(_str_list(data.get('params'), path, f'{where}.params')):
        p = Path(rel) if Path(rel).is_absolute() else base / rel
        _expect(p.is_file(), path, f'{where}.params[{i}]', rel,
                f'params file not found (looked for {p})')
        params.append(p.resolve())
    parameters = data.get('parameters') or {}
    _expect(isinstance(parameters, dict), path, f'{where}.parameters', parameters,
            'must be a mapping of parameter names to values')
    remaps = data.get('remaps') or {}
    _expect(isinstance(remaps, dict), path, f'{where}.remaps', remaps,
            'must be a mapping from topic to topic')
    for src, dst in remaps.items():
        for v in (src, dst):
            _expect(isinstance(v, str) and _TOPIC.match(v), path, f'{where}.remaps.{src}', v,
                    'must be a topic name')
    namespace = data.get('namespace') or ''
    _expect(isinstance(namespace, str) and _NAMESPACE.match(namespace), path,
            f'{where}.namespace', namespace, "must be '' or an absolute name like /uav1")
    respawn = _bool(data.get('respawn', False), path, f'{where}.respawn')
    respawn_max = _number(data.get('respawn_max', 3), path, f'{where}.respawn_max', 0, 1000,
                          integer=True)
    args = _str_list(data.get('args'), path, f'{where}.args')
    enabled = _bool(data.get('enabled', True), path, f'{where}.enabled')
    spec = NodeSpec(name, package, executable, tuple(params), dict(_flatten(parameters)),
                    tuple(remaps.items()), namespace, respawn, respawn_max, args)
    return spec if enabled else None


def _facts(value, path, base):
    """
    Return the mission's facts file (absolute), or None: a ROS params file of ``/**`` only.

    It holds only the mission facts (uav_common.facts: safety_radius, kappa_max, cruise_speed,
    yaw_rate_limit), as numbers.
    """
    if value is None:
        return None
    _expect(isinstance(value, str) and value, path, 'facts', value,
            'must be the file name of a ROS params file with a /** section')
    p = Path(value) if Path(value).is_absolute() else base / value
    _expect(p.is_file(), path, 'facts', value, f'facts file not found (looked for {p})')
    data = load_yaml(p, 'facts file')
    _expect(isinstance(data, dict) and list(data) == ['/**']
            and isinstance(data['/**'], dict) and list(data['/**']) == ['ros__parameters']
            and isinstance(data['/**']['ros__parameters'], dict), p, '<top level>',
            sorted(map(str, data)) if isinstance(data, dict) else data,
            'a facts file is "/**: ros__parameters: {fact: value}" and nothing else')
    values = data['/**']['ros__parameters']
    for key, v in values.items():
        _expect(key in FACTS, p, f'/**.ros__parameters.{key}', v,
                f'not a mission fact{renamed_hint(key)} (the facts: {", ".join(FACTS)}; '
                "other parameters go in a node's params files)")
        _number(v, p, f'/**.ros__parameters.{key}', 0.0, 1e4)
    # each node's merged parameters are checked against its schema later, the turn-rate rule
    # with the speed each vehicle flies (a fleet's vehicles may fly another than cruise_speed)
    return p.resolve()


def _reference(data, path):
    """Return the mission's published reference decision ({} without one), validated."""
    if data is None:
        return {}
    _expect(isinstance(data, dict), path, 'reference', data, 'must be a mapping')
    _unknown_keys(data, REFERENCE_KEYS, path, 'reference.')
    out = {}
    if 'source' in data:
        _expect(isinstance(data['source'], str), path, 'reference.source', data['source'],
                'must be a string')
        out['source'] = data['source']
    if 'interrupt_point' in data:
        q = data['interrupt_point']
        _expect(isinstance(q, list) and len(q) == 2, path, 'reference.interrupt_point', q,
                'must be [x, y] in metres')
        out['interrupt_point'] = [_number(v, path, 'reference.interrupt_point', -1e5, 1e5)
                                  for v in q]
    if 'turn_angle_deg' in data:
        out['turn_angle_deg'] = _number(data['turn_angle_deg'], path, 'reference.turn_angle_deg',
                                        -360.0, 360.0)
    return out


def _with_facts(spec, facts, path):
    """Return ``spec`` reading the facts file first; refuse a fact it sets itself."""
    sources = []
    for p in spec.params:             # every section (a fleet template's may be namespaced)
        data = load_yaml(p, 'params file')
        for section in (data.values() if isinstance(data, dict) else ()):
            if isinstance(section, dict) and isinstance(section.get('ros__parameters'), dict):
                sources.append((str(p), _flatten(section['ros__parameters'])))
    sources.append((f'{path}: nodes.{spec.name}.parameters', spec.parameters))
    for where, values in sources:
        for key in values:
            if key in FACTS:
                raise MissionError(
                    f'{where} sets {key} for node {spec.name}; {key} is a mission fact, and '
                    f'with facts: {facts} every node reads it from there (remove it here; a '
                    "fleet vehicle's speed and parameters may still set it for that vehicle)")
    return replace(spec, params=(facts, *spec.params))


def _scenario(data, path, nodes):
    data = data or {}
    _expect(isinstance(data, dict), path, 'scenario', data, 'must be a mapping')
    _unknown_keys(data, SCENARIO_KEYS, path, 'scenario.')
    mode = data.get('mode', 'lockstep')
    _expect(mode in MODES, path, 'scenario.mode', mode, f'must be one of {MODES}')
    timeout = data.get('timeout')
    if timeout is not None:
        timeout = _number(timeout, path, 'scenario.timeout', 0.1, 1e5)
    seed = data.get('seed')
    if seed is not None:
        seed = _number(seed, path, 'scenario.seed', 0, 2**31 - 1, integer=True)
    lockstep_timeout = data.get('lockstep_timeout')
    if lockstep_timeout is not None:
        lockstep_timeout = _number(lockstep_timeout, path, 'scenario.lockstep_timeout',
                                   1e-3, 60.0)
    obstacles = data.get('obstacles') or {}
    _expect(isinstance(obstacles, dict), path, 'scenario.obstacles', obstacles,
            f'must be a mapping with keys among {OBSTACLE_KEYS}')
    out_obst = {}
    for key, values in obstacles.items():
        _expect(key in OBSTACLE_KEYS, path, f'scenario.obstacles.{key}', values,
                f'unknown key (allowed: {", ".join(OBSTACLE_KEYS)})')
        _expect(isinstance(values, list) and all(
            isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
            for v in values), path, f'scenario.obstacles.{key}', values,
            'must be a list of finite numbers')
        out_obst[key] = tuple(float(v) for v in values)
    _expect('paper_scenario' not in data, path, 'scenario.paper_scenario',
            data.get('paper_scenario'),
            'was removed: the completed section 5 numbers are now written in the mission '
            "files (config/mission_paper.yaml's scenario.obstacles and config/paper/*.yaml); "
            'copy them from there')
    fleet_plan = _bool(data.get('fleet_plan', True), path, 'scenario.fleet_plan')
    traffic = _bool(data.get('traffic', False), path, 'scenario.traffic')
    sim_node = data.get('sim_node', 'uav_sim')
    _expect(isinstance(sim_node, str), path, 'scenario.sim_node', sim_node,
            'must be the name of a node of the mission')
    _expect(sim_node in nodes, path, 'scenario.sim_node', sim_node,
            f'must name one of the nodes ({", ".join(sorted(nodes))})')
    return Scenario(
        mode=mode, timeout=timeout,
        wall_timeout=_number(data.get('wall_timeout', 600.0), path, 'scenario.wall_timeout',
                             1.0, 1e6),
        startup_timeout=_number(data.get('startup_timeout', 60.0), path,
                                'scenario.startup_timeout', 1.0, 3600.0),
        heartbeat_timeout=_number(data.get('heartbeat_timeout', 10.0), path,
                                  'scenario.heartbeat_timeout', 0.0, 3600.0),
        seed=seed, obstacles=out_obst, sim_node=sim_node, lockstep_timeout=lockstep_timeout,
        fleet_plan=fleet_plan, traffic=traffic)


def _recording(data, path):
    if isinstance(data, bool):
        return Recording(enabled=data)
    data = data or {}
    _expect(isinstance(data, dict), path, 'recording', data, 'must be a mapping or a bool')
    _unknown_keys(data, RECORDING_KEYS, path, 'recording.')
    directory = data.get('dir')
    _expect(directory is None or isinstance(directory, str), path, 'recording.dir', directory,
            'must be a folder name or null')
    exclude = data.get('exclude')
    if exclude is not None:
        _expect(isinstance(exclude, str), path, 'recording.exclude', exclude,
                'must be a regular expression')
        try:
            re.compile(exclude)
        except re.error as err:
            raise _err(path, 'recording.exclude', exclude, f'bad regular expression: {err}') \
                from None
    return Recording(enabled=_bool(data.get('enabled', True), path, 'recording.enabled'),
                     dir=directory, topics=_str_list(data.get('topics'), path,
                                                     'recording.topics'),
                     exclude=exclude)


def parse_mission(data, path, known=None):
    """
    Validate a mission mapping; return a :class:`Mission`.

    Parameters
    ----------
    data : object
        The parsed YAML.
    path : path
        The mission file (relative params paths start from its folder; errors name it).
    known : dict, optional
        {package: set of executables} to check against (:func:`known_executables`); None
        skips that check.

    Raises
    ------
    MissionError
        Anything wrong: unknown key, node, package or executable, missing params file, a bad
        value in the file or in a params file (checked against the package's schema).

    """
    path = Path(path)
    base = path.resolve().parent
    _expect(isinstance(data, dict), path, '<top level>', data, 'a mission file is a mapping')
    _unknown_keys(data, TOP_KEYS, path, '')
    raw_nodes = data.get('nodes')
    _expect(isinstance(raw_nodes, dict) and raw_nodes, path, 'nodes', raw_nodes,
            'required: a mapping of node names to {package, executable, params, ...}')
    nodes = [n for n in (_node(name, d, path, base, known) for name, d in raw_nodes.items())
             if n is not None]
    _expect(nodes, path, 'nodes', list(raw_nodes), 'every node is disabled')
    facts = _facts(data.get('facts'), path, base)
    if facts is not None:
        nodes = [_with_facts(n, facts, path) for n in nodes]
    by_name = {n.name: n for n in nodes}
    fqns = [n.fqn for n in nodes]
    _expect(len(set(fqns)) == len(fqns), path, 'nodes', fqns, 'two nodes share one name')
    scenario = _scenario(data.get('scenario'), path, by_name)
    recording = _recording(data.get('recording'), path)
    result = data.get('result')
    _expect(result is None or isinstance(result, str), path, 'result', result,
            'must be a file name or null')
    name = data.get('name', path.stem)
    _expect(isinstance(name, str) and name, path, 'name', name, 'must be a non-empty string')
    vehicles = _vehicles(data.get('vehicles'), path, by_name, scenario.sim_node)
    process = data.get('process', 'per_node')
    _expect(process in PROCESS_MODES, path, 'process', process,
            f'must be one of {PROCESS_MODES}')
    fleet = None
    if vehicles:
        nodes, fleet = _fleet_nodes(nodes, vehicles, scenario, path)
    mission = Mission(path=path, name=name, nodes=tuple(nodes), scenario=scenario,
                      recording=recording, result=result,
                      description=str(data.get('description', '')), vehicles=vehicles,
                      fleet=fleet, process=process, facts=facts,
                      reference=_reference(data.get('reference'), path))
    check_mission_parameters(mission)
    return mission


@dataclass(frozen=True)
class VehicleSpec:
    """One vehicle of a fleet mission: name (= namespace), poses [m, m, rad], speed [m/s]."""

    name: str
    start: tuple
    goal: tuple
    speed: float
    parameters: dict = field(default_factory=dict)


def _pose(value, path, key):
    _expect(isinstance(value, list) and len(value) == 3 and all(
        isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
        for v in value), path, key, value, 'must be [x, y, yaw] (three finite numbers, m, m, '
                                           'rad)')
    return tuple(float(v) for v in value)


def _vehicles(data, path, nodes, sim_node):
    if data is None:
        return ()
    _expect(isinstance(data, list) and data, path, 'vehicles', data,
            'must be a non-empty list of {name, start, goal, speed}')
    out = []
    for i, v in enumerate(data):
        where = f'vehicles[{i}]'
        _expect(isinstance(v, dict), path, where, v, 'must be a mapping')
        _unknown_keys(v, VEHICLE_KEYS, path, where + '.')
        name = v.get('name')
        _expect(isinstance(name, str) and _NAME.match(name), path, f'{where}.name', name,
                'required: letters, digits and _, starting with a letter (the namespace)')
        _expect(name not in {o.name for o in out}, path, f'{where}.name', name,
                'two vehicles share one name')
        start = _pose(v.get('start'), path, f'{where}.start')
        goal = _pose(v.get('goal'), path, f'{where}.goal')
        speed = _number(v.get('speed'), path, f'{where}.speed', 0.1, 500.0)
        params = v.get('parameters') or {}
        _expect(isinstance(params, dict) and all(
            isinstance(k, str) and isinstance(p, dict) for k, p in params.items()), path,
            f'{where}.parameters', params, 'must map node names to {parameter: value}')
        for node in params:
            _expect(node in nodes and node != sim_node, path, f'{where}.parameters.{node}',
                    params[node], f'must name a per-vehicle node of the mission (one of '
                                  f'{sorted(n for n in nodes if n != sim_node)})')
        out.append(VehicleSpec(name, start, goal, speed,
                               {k: dict(_flatten(p)) for k, p in params.items()}))
    return tuple(out)


def vehicle_parameters(package, vehicle):
    """Return what a fleet mission sets on a vehicle's node of ``package`` (ROS names)."""
    if package == 'ph_planner':
        return {'start_x': vehicle.start[0], 'start_y': vehicle.start[1],
                'start_yaw': vehicle.start[2], 'goal_x': vehicle.goal[0],
                'goal_y': vehicle.goal[1], 'goal_yaw': vehicle.goal[2],
                'cruise_speed': vehicle.speed, 'start_from_odom': False}
    if package in ('vo_avoider', 'backstep_tracker'):
        return {'cruise_speed': vehicle.speed}
    return {}


def fleet_sim_parameters(vehicles):
    """Return the simulator parameters of a fleet (``uav_sim.config`` fleet.*)."""
    return {'fleet.names': [v.name for v in vehicles],
            'fleet.x0': [v.start[0] for v in vehicles],
            'fleet.y0': [v.start[1] for v in vehicles],
            'fleet.yaw0': [v.start[2] for v in vehicles],
            'fleet.speed': [v.speed for v in vehicles],
            'fleet.goal_x': [v.goal[0] for v in vehicles],
            'fleet.goal_y': [v.goal[1] for v in vehicles]}


def _fleet_nodes(nodes, vehicles, scenario, path):
    """Replicate every node but the simulator per vehicle; plan the fleet if asked."""
    for spec in nodes:
        if spec.name != scenario.sim_node:
            _expect(not spec.namespace, path, f'nodes.{spec.name}.namespace', spec.namespace,
                    "a fleet mission puts each per-vehicle node in its vehicle's namespace; "
                    'leave namespace empty')
    out, planned = [], None
    for spec in nodes:
        if spec.name == scenario.sim_node:
            out.append(spec)
    for v in vehicles:
        for spec in nodes:
            if spec.name == scenario.sim_node:
                continue
            params = {**vehicle_parameters(spec.package, v), **spec.parameters,
                      **v.parameters.get(spec.name, {})}
            remaps = dict(spec.remaps)
            if not scenario.traffic:      # the world's feed; with traffic, the vehicle's own
                remaps.setdefault('obstacles', '/obstacles')
            elif spec.package == 'vo_avoider':     # the others' paths: their intent
                params.setdefault('traffic_vehicles',
                                  [w.name if w.name != v.name else '' for w in vehicles])
            out.append(NodeSpec(spec.name, spec.package, spec.executable, spec.params, params,
                                tuple(remaps.items()), f'/{v.name}', spec.respawn,
                                spec.respawn_max, spec.args, vehicle=v.name))
    if scenario.fleet_plan:
        planned = _plan_fleet(out, vehicles, path, scenario.traffic)
        vias = {v.name: via for v, via in zip(vehicles, planned.via, strict=True)}
        out = [NodeSpec(**{**{f.name: getattr(s, f.name) for f in fields(s)}, 'parameters': {
                   **s.parameters, 'via_x': [p[0] for p in vias[s.vehicle]],
                   'via_y': [p[1] for p in vias[s.vehicle]],
                   'via_yaw': [p[2] for p in vias[s.vehicle]]}})
               if s.package == 'ph_planner' and s.vehicle else s for s in out]
    return out, planned


def _plan_fleet(specs, vehicles, path, traffic=False):
    """Plan the fleet with the config of the mission's planners; a MissionError says why not."""
    try:
        from ph_planner.config import PlannerConfig
        from ph_planner.fleet import FleetPlanningError, Vehicle, plan_fleet
    except ImportError as err:
        raise MissionError(f'{path}: scenario.fleet_plan needs ph_planner: {err}') from None
    planners = [s for s in specs if s.package == 'ph_planner' and s.vehicle]
    if not planners:
        raise MissionError(f'{path}: scenario.fleet_plan is true but the mission has no '
                           'ph_planner node')
    merged = {}
    for p in planners[0].params:
        merged.update(read_params_file(p, planners[0].fqn))
    merged.update(planners[0].parameters)
    margin = FLEET_PLAN_MARGIN
    avoiders = [s for s in specs if s.package == 'vo_avoider' and s.vehicle]
    if traffic and avoiders:
        values = {}
        for p in avoiders[0].params:
            values.update(read_params_file(p, avoiders[0].fqn))
        values.update(avoiders[0].parameters)
        margin += float(values.get('clearance_margin',
                                   schema_default('vo_avoider', 'clearance_margin') or 0.0))
    try:
        cfg = PlannerConfig().updated({k: v for k, v in merged.items()
                                       if k not in COMMON_PARAMETERS})
        fleet = [Vehicle(v.name, v.start, v.goal, v.speed) for v in vehicles]
        plan = plan_fleet(fleet, cfg.kappa_max, cfg.safety_radius, margin=margin,
                          config=cfg.planning())
    except (FleetPlanningError, ValueError, TypeError) as err:
        raise MissionError(f'{path}: vehicles: the fleet plan failed: {err}') from None
    if not plan.separated:
        i, j, c = plan.worst
        raise MissionError(f'{path}: vehicles: the fleet plan cannot separate '
                           f'{vehicles[i].name} and {vehicles[j].name}: their safety circles '
                           f'overlap by {-c.margin:.2f} m at t = {c.time:.2f} s')
    return plan


def node_overrides(mission, spec, mode=None):
    """
    Return what the mission sets on a node after its params files (ROS names).

    In order: the inline ``parameters``, and for the simulator node the scenario's mode,
    timeout, seed, lockstep_timeout and obstacles.

    """
    out = dict(spec.parameters)
    if spec.name == mission.scenario.sim_node and not spec.vehicle:
        if mission.vehicles:
            out.update(fleet_sim_parameters(mission.vehicles))
            out['fleet_traffic'] = mission.scenario.traffic
            if _fleet_intent(mission):
                out['lockstep_intent_topic'] = topics.AVOIDER_INTENT
        out.update(mission.scenario.sim_parameters(mode))
    return out


def node_parameters(mission, spec, mode=None):
    """Return the merged parameters of a node: its params files, then its overrides."""
    merged = {}
    for p in spec.params:
        merged.update(read_params_file(p, spec.fqn))
    merged.update(node_overrides(mission, spec, mode))
    return merged


def _fleet_intent(mission):
    """
    Say whether every avoider of a fleet with traffic predicts the others along their paths.

    Then the simulator's lockstep waits for their acknowledgements of each new path
    (``lockstep_intent_topic``); an avoider with ``traffic_intent: false`` sends none, so one
    such avoider turns the wait off for the whole fleet (the others still use the paths, but
    the step they first do so is then not deterministic).
    """
    if not mission.scenario.traffic:
        return False
    avoiders = [s for s in mission.nodes if s.package == 'vo_avoider' and s.vehicle]
    default = schema_default('vo_avoider', 'traffic_intent')
    return bool(avoiders) and all(
        node_parameters(mission, s).get('traffic_intent', default) is True and
        node_parameters(mission, s).get('traffic_vehicles') for s in avoiders)


def schema_default(package, name):
    """Return the default of parameter ``name`` in a package's config schema, or None."""
    import dataclasses
    import importlib

    if package not in SCHEMAS:
        return None
    module, cls = SCHEMAS[package]
    schema = getattr(importlib.import_module(module), cls)
    for f in dataclasses.fields(schema):
        if f.name == name and f.default is not dataclasses.MISSING:
            return f.default
    return None


def check_mission_parameters(mission, mode=None):
    """Check every params file alone, then each node's merged parameters, against schemas."""
    for spec in mission.nodes:
        for p in spec.params:
            check_parameters(spec.package, read_params_file(p, spec.fqn),
                             f'{p} (node {spec.label})', partial=True)
        if spec.parameters:
            check_parameters(spec.package, spec.parameters,
                             f'{mission.path}: nodes.{spec.name}.parameters'
                             + (f' (vehicle {spec.vehicle})' if spec.vehicle else ''),
                             partial=True, explicit=True)
        check_parameters(spec.package, node_parameters(mission, spec, mode),
                         f'{mission.path}: node {spec.label} (params files '
                         f'{[str(p) for p in spec.params]} with the scenario)')
    radii = {spec.label: node_parameters(mission, spec, mode).get(
        'safety_radius', schema_default(spec.package, 'safety_radius'))
        for spec in mission.nodes if spec.package in SAFETY_RADIUS_PACKAGES}
    given = {k: float(v) for k, v in radii.items() if v is not None}
    if len(set(given.values())) > 1:
        raise MissionError(f'{mission.path}: safety_radius (R_s) differs between nodes: '
                           f'{given}; the simulator, planner and avoider must use one R_s')
    # the avoider verifies the path the planner will build: they must plan alike
    shaping = [s for s in mission.nodes if s.package in ('ph_planner', 'vo_avoider')]
    for name in SHARED_PLANNING:
        values = {s.label: node_parameters(mission, s, mode).get(
            name, schema_default(s.package, name)) for s in shaping}
        same = {repr(float(v)) if isinstance(v, (int, float)) and not isinstance(v, bool)
                else repr(v) for v in values.values()}
        if len(same) > 1:
            raise MissionError(f'{mission.path}: {name} differs between the planner and the '
                               f"avoider: {values}; the avoider verifies the planner's path, "
                               'so they must share it (put it in a /** section)')
    _check_turn_rate(mission, mode)
    _check_roll_in(mission, mode)


def _check_turn_rate(mission, mode):
    """
    Check that each vehicle can fly the tightest turn its planner plans: kappa_max v <= omega_max.

    A path of curvature kappa_max flown at the cruise speed v asks for a yaw rate kappa_max v;
    the simulator's and the vehicle's tracker's ``yaw_rate_limit`` must allow it (the paper
    mission: 0.01 1/m x 50 m/s = 0.5 rad/s within 0.6; uav_common.facts.check_turn_rate, which
    the planner applies to its own three values too). Checked where R_s is.
    """
    def value(spec, name):
        return float(node_parameters(mission, spec, mode).get(
            name, schema_default(spec.package, name)))

    limits = [(f'simulator {s.label}', value(s, 'yaw_rate_limit'), None)
              for s in mission.nodes if s.package == 'uav_sim']
    limits += [(f'tracker {s.label}', value(s, 'yaw_rate_limit'), s.vehicle)
               for s in mission.nodes if s.package == 'backstep_tracker']
    for spec in mission.nodes:
        if spec.package != 'ph_planner':
            continue
        kappa, v = value(spec, 'kappa_max'), value(spec, 'cruise_speed')
        for what, limit, vehicle in limits:
            if vehicle not in (None, spec.vehicle):
                continue                 # another vehicle's tracker
            try:
                mission_facts.check_turn_rate(kappa, v, limit)
            except ValueError as err:
                raise MissionError(f'{mission.path}: node {spec.label}: {err} of the '
                                   f'{what}') from None


def _check_roll_in(mission, mode):
    """
    Check that a roll-limited simulator (yaw_accel_limit A > 0) can fly what is planned.

    The curvature rate of a transition segment flown at speed v asks for a yaw acceleration
    of kappa_rate_max v^2 (omega = kappa v); the planner's must not exceed A, nor may the
    tracker's slew limit.
    """
    sims = [s for s in mission.nodes if s.package == 'uav_sim']
    if not sims:
        return
    accel = float(node_parameters(mission, sims[0], mode).get(
        'yaw_accel_limit', schema_default('uav_sim', 'yaw_accel_limit')) or 0.0)
    if accel <= 0.0:
        return
    for spec in mission.nodes:
        values = node_parameters(mission, spec, mode)
        if spec.package == 'ph_planner':
            rate = float(values.get('kappa_rate_max', schema_default(spec.package,
                                                                      'kappa_rate_max')))
            v = float(values.get('cruise_speed', schema_default(spec.package, 'cruise_speed')))
            if rate * v * v > accel * (1 + 1e-9):
                raise MissionError(
                    f'{mission.path}: node {spec.label}: kappa_rate_max {rate:g} 1/m^2 at '
                    f'cruise_speed {v:g} m/s asks for a yaw acceleration of {rate * v * v:g} '
                    f"rad/s^2, more than the simulator's yaw_accel_limit {accel:g}; set "
                    f'kappa_rate_max <= {accel / (v * v):.6g}')
        if spec.package == 'backstep_tracker':
            slew = float(values.get('yaw_accel_limit', schema_default(spec.package,
                                                                       'yaw_accel_limit')))
            if slew > accel * (1 + 1e-9):
                raise MissionError(
                    f'{mission.path}: node {spec.label}: yaw_accel_limit {slew:g} rad/s^2 is '
                    f"above the simulator's {accel:g}: the tracker would command yaw-rate "
                    'steps the vehicle cannot fly')


def load_mission(path, known='installed'):
    """
    Read and validate a mission file.

    Parameters
    ----------
    path : path
        The mission YAML.
    known : dict or 'installed' or None
        Executables to check against; 'installed' asks the installed distributions.

    Returns
    -------
    Mission

    """
    data = load_yaml(path, 'mission file')
    if known == 'installed':
        pkgs = {n.get('package') for n in (data.get('nodes') or {}).values()
                if isinstance(n, dict)} if isinstance(data, dict) and isinstance(
                    data.get('nodes'), dict) else set()
        known = known_executables(sorted(p for p in pkgs if isinstance(p, str)))
    return parse_mission(data, path, known)


def overrides_yaml(values):
    """Return a ROS params file text (``/**: ros__parameters:``) with these values."""
    nested = {}
    for key, value in values.items():
        *parents, leaf = key.split('.')
        d = nested
        for part in parents:
            d = d.setdefault(part, {})
        d[leaf] = list(value) if isinstance(value, tuple) else value
    return yaml.safe_dump({'/**': {'ros__parameters': nested}}, sort_keys=True)
