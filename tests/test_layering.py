"""Pure modules never import rclpy or a *_msgs package (HOUSE_STYLE.md rule one)."""

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / 'src'
# Node modules, shared ROS helpers (``*_ros.py``) and the orchestration/bag tools may use ROS.
ROS_PACKAGES = {'uav_bringup'}


def _is_ros_module(path):
    return (path.name.endswith('_node.py') or path.name.endswith('_ros.py')
            or path.parent.name in ROS_PACKAGES)


def _pure_modules():
    return sorted(p for p in SRC.glob('*/*/*.py') if not _is_ros_module(p))


def _ros_imports(path):
    tree = ast.parse(path.read_text(), filename=str(path))
    bad = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names = [node.module]
        else:
            continue
        for name in names:
            top = name.split('.')[0]
            if top in ('rclpy', 'rosidl_runtime_py', 'rosbags', 'mcap_ros2') or \
                    top.endswith('_msgs') or top.endswith('_interfaces'):
                bad.append(f'{path.relative_to(SRC)}:{node.lineno} imports {name}')
    return bad


def test_there_are_pure_modules_to_check():
    assert len(_pure_modules()) >= 6


@pytest.mark.parametrize('path', _pure_modules(), ids=lambda p: str(p.relative_to(SRC)))
def test_pure_module_has_no_ros_import(path):
    assert _ros_imports(path) == []


def _found_in(tmp_path, relative, text, checker):
    """Return what ``checker`` finds in a file ``text`` at ``relative`` under a stand-in SRC."""
    global SRC
    bad = tmp_path / relative
    bad.parent.mkdir(parents=True)
    bad.write_text(text)
    saved, SRC = SRC, tmp_path
    try:
        return checker(bad)
    finally:
        SRC = saved


def test_checker_catches_a_ros_import(tmp_path):
    found = _found_in(tmp_path, 'pkg/pkg/maths.py',
                      'import numpy\nfrom nav_msgs.msg import Path\nimport rclpy.node\n',
                      _ros_imports)
    assert len(found) == 2


def _package_modules():
    return sorted(p for p in SRC.glob('*/*/*.py'))


def _module_name(path):
    return f'{path.parent.name}.{path.stem}'


def _imports(path):
    tree = ast.parse(path.read_text(), filename=str(path))
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            yield node.lineno, node.module, [a.name for a in node.names]
        elif isinstance(node, ast.Import):
            for a in node.names:
                yield node.lineno, a.name, []


@pytest.mark.parametrize('path', _package_modules(), ids=lambda p: str(p.relative_to(SRC)))
def test_no_module_imports_another_modules_underscore_names(path):
    own = _module_name(path)
    bad = [f'{path.relative_to(SRC)}:{line} imports {name} from {module}'
           for line, module, names in _imports(path) if module != own
           for name in names if name.startswith('_') and not name.startswith('__')]
    assert bad == []


@pytest.mark.parametrize('path', _package_modules(), ids=lambda p: str(p.relative_to(SRC)))
def test_no_package_imports_the_evaluation(path):
    if path.parent.name == 'uav_eval':
        return
    bad = [f'{path.relative_to(SRC)}:{line} imports {module}'
           for line, module, _ in _imports(path) if module.split('.')[0] == 'uav_eval']
    assert bad == []


#: What uav_bringup (the orchestration, bag and view tools) may import from the stack's other
#: packages: their parameter schemas and the fleet planning call; uav_common freely.
BRINGUP_MAY_IMPORT = ('ph_planner.config', 'ph_planner.fleet', 'vo_avoider.config',
                      'backstep_tracker.config', 'uav_sim.config')
STACK_PACKAGES = ('ph_planner', 'vo_avoider', 'backstep_tracker', 'uav_sim', 'uav_eval')


def _internal_imports(path):
    return [f'{path.relative_to(SRC)}:{line} imports {module}'
            for line, module, _ in _imports(path)
            if module.split('.')[0] in STACK_PACKAGES and module not in BRINGUP_MAY_IMPORT]


@pytest.mark.parametrize('path', sorted(SRC.glob('uav_bringup/uav_bringup/*.py')),
                         ids=lambda p: p.name)
def test_bringup_imports_no_packages_internals(path):
    assert _internal_imports(path) == []


def test_internals_checker_catches_one(tmp_path):
    found = _found_in(tmp_path, 'uav_bringup/uav_bringup/w.py',
                      'from vo_avoider.config import AvoiderConfig\n'
                      'def f():\n    from vo_avoider.report import printed_decision\n'
                      'import uav_eval.lockstep\n', _internal_imports)
    assert len(found) == 2
