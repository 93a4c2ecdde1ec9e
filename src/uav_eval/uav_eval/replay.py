"""
Replay an encounter through the real nodes: the mission file for ``uav-mission``.

:func:`mission_for` returns the mission (docs/uav_bringup.md, mission file) of an encounter: the
four nodes of config/mission_paper.yaml with their params files from config/paper/, plus
inline parameters for the encounter's start, goal, speed, limits, sensor range, R_s, wind,
sideslip and law, and ``scenario.obstacles`` for the obstacles. ``uav-mission --encounter ID``
(the orchestrator's) can build its mission with it; ``uav-eval --replay ID --out DIR`` writes
it to ``DIR/mission_<seed>_<index>.yaml``, which ``uav-mission`` runs as any mission file.

Gusts: the simulator node draws its gusts from ``SeedSequence(seed)``, the batch from
``SeedSequence(seed, spawn_key=(index, 1))``; the streams differ. With ``gusts=False`` the
replay has none, and neither has the batch run of :func:`batch_twin` (same encounter, gust
sigma 0), so the two should agree to tracking tolerance.
"""

from dataclasses import replace
import math
from pathlib import Path

from uav_eval.encounters import generate, parse_id
from uav_eval.lockstep import CONFIGURATIONS, avoider_config, tracker_config

#: Where config/paper/*.yaml live (the repository's config/, editable install).
CONFIG_DIR = Path(__file__).resolve().parents[3] / 'config'
LOCKSTEP_WALL_TIMEOUT = 600.0


def batch_twin(encounter, gusts=False):
    """Return the encounter the replay mission describes (gusts removed unless ``gusts``)."""
    return encounter if gusts else replace(encounter, gust_std=0.0)


def mission_for(encounter, config='bands', gusts=False, config_dir=None):
    """
    Return the mission dict (docs/uav_bringup.md) that flies ``encounter`` on the nodes.

    Parameters
    ----------
    encounter : Encounter or str or tuple
        The encounter, or its ID 'seed:index' / (seed, index).
    config : str
        'bands', 'paper_verified', 'paper_printed' or 'paper_verified/<law>' (the node stack
        has no direct_vo and always avoids; no_avoidance maps to a detection range of 1 m).
    gusts : bool
        Keep the encounter's gust sigma (its stream then differs from the batch's).
    config_dir : path, optional
        Folder holding paper/*.yaml (default: the repository's config/).

    Returns
    -------
    dict
        Ready for ``yaml.safe_dump``; write it to a file and run ``uav-mission FILE``.

    """
    if isinstance(encounter, str):
        encounter = generate(*parse_id(encounter))
    elif isinstance(encounter, tuple):
        encounter = generate(*encounter)
    if config not in CONFIGURATIONS or config == 'direct_vo':
        raise ValueError(f'config={config!r} must be one of '
                         f'{[c for c in CONFIGURATIONS if c != "direct_vo"]}')
    enc = batch_twin(encounter, gusts)
    mode, law = CONFIGURATIONS[config]
    base = Path(config_dir) if config_dir is not None else CONFIG_DIR
    paper = base / 'paper'
    sx, sy, syaw = enc.start
    gx, gy, gyaw = enc.goal
    sim = {'x0': sx, 'y0': sy, 'yaw0': syaw, 'cruise_speed': enc.speed,
           'yaw_rate_limit': enc.yaw_rate_limit, 'goal_x': gx, 'goal_y': gy,
           'goal_tolerance': enc.goal_tolerance, 'safety_radius': enc.safety_radius,
           'wind_x': enc.wind[0], 'wind_y': enc.wind[1], 'gust_std': enc.gust_std,
           'gust_tau': enc.gust_tau, 'sideslip_amplitude': enc.sideslip_amplitude,
           'sideslip_frequency': enc.sideslip_frequency,
           'sideslip_phase': enc.sideslip_phase}
    planner = {'start_x': sx, 'start_y': sy, 'start_yaw': syaw, 'goal_x': gx, 'goal_y': gy,
               'goal_yaw': gyaw, 'kappa_max': enc.kappa_max, 'cruise_speed': enc.speed,
               'safety_radius': enc.safety_radius, 'yaw_rate_limit': enc.yaw_rate_limit}
    acfg = avoider_config(enc, mode if mode != 'none' else 'bands')   # the batch's own
    avoider = {'decision': acfg.decision,
               'detection_range': acfg.detection_range if mode != 'none' else 1.0,
               'safety_radius': acfg.safety_radius, 'kappa_max': acfg.kappa_max,
               'yaw_rate_limit': acfg.yaw_rate_limit, 'cruise_speed': acfg.cruise_speed,
               'verify': acfg.verify}
    tcfg = tracker_config(enc, law)                                  # the batch's own
    tracker = {'law': tcfg.law, 'cruise_speed': tcfg.cruise_speed,
               'yaw_rate_limit': tcfg.yaw_rate_limit,
               'curvature_limit': tcfg.curvature_limit}
    obstacles = {'x': [o.position[0] for o in enc.obstacles],
                 'y': [o.position[1] for o in enc.obstacles],
                 'vx': [o.velocity[0] for o in enc.obstacles],
                 'vy': [o.velocity[1] for o in enc.obstacles],
                 'radius': [o.radius for o in enc.obstacles]}

    def node(package, executable, params_file, parameters):
        return {'package': package, 'executable': executable,
                'params': [str(paper / params_file)],
                'parameters': {k: _plain(v) for k, v in parameters.items()}}

    return {
        'name': f'encounter_{enc.seed}_{enc.index}',
        'description': f'uav-eval encounter {enc.id} ({enc.kind}, {len(enc.obstacles)} '
                       f'obstacle(s)), configuration {config}.',
        'nodes': {
            'uav_sim': node('uav_sim', 'uav_sim_node', 'uav_sim.yaml', sim),
            'ph_planner': node('ph_planner', 'ph_planner_node', 'ph_planner.yaml', planner),
            'vo_avoider': node('vo_avoider', 'vo_avoider_node', 'vo_avoider.yaml', avoider),
            'backstep_tracker': node('backstep_tracker', 'backstep_tracker_node',
                                     'backstep_tracker.yaml', tracker),
        },
        'scenario': {'mode': 'lockstep', 'timeout': float(math.ceil(enc.timeout)),
                     'wall_timeout': LOCKSTEP_WALL_TIMEOUT, 'seed': int(enc.seed % 2**31),
                     'sim_node': 'uav_sim',
                     'obstacles': {k: [_plain(x) for x in v] for k, v in obstacles.items()}},
        'recording': {'enabled': False},
        'result': None,
    }


def _plain(v):
    if isinstance(v, bool) or isinstance(v, str):
        return v
    return float(v)


def mission_yaml(encounter, config='bands', gusts=False, config_dir=None):
    """Return :func:`mission_for` as YAML text."""
    import yaml

    return yaml.safe_dump(mission_for(encounter, config, gusts, config_dir), sort_keys=False)


def write_mission(path, encounter, config='bands', gusts=False, config_dir=None):
    """Write the replay mission of ``encounter`` to ``path``; return the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(mission_yaml(encounter, config, gusts, config_dir))
    return path
