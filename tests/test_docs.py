"""What the docs and the package manifests say, checked against the code mechanically: every
path a doc cites exists, every scenario is in every command's help, every package.xml declares
what its package imports (so a rosdep install gets it)."""

import ast
import re
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
DOCS = [REPO / 'README.md', *sorted((REPO / 'docs').glob('*.md'))]
PACKAGES = ('mower_control', 'mower_sim', 'mower_msgs_py')
# rosdep keys of the third-party modules the packages import (the ROS ones are packages).
ROSDEP = {'numpy': 'python3-numpy', 'scipy': 'python3-scipy', 'yaml': 'python3-yaml',
          'numba': 'python3-numba', 'shapely': 'python3-shapely', 'pymap3d': 'python3-pymap3d',
          'matplotlib': 'python3-matplotlib', 'PIL': 'python3-pil',
          'rosbags': 'python3-rosbags-pip', 'distributed': 'python3-distributed',
          'dask': 'python3-dask', 'psutil': 'python3-psutil', 'filterpy': 'python3-filterpy-pip',
          'foxglove': 'python3-foxglove-sdk-pip', 'websockets': 'python3-websockets'}
ROS_PREFIXES = ('rclpy', 'ament_index_python', 'launch', 'launch_ros', 'builtin_interfaces',
                'rosidl_runtime_py')
CITED = re.compile(r'`((?:src|config|tests|docs|ros2_ws|\.ci)/[^`\s]+)`')


def cited_paths(text: str):
    for path in CITED.findall(text):
        path = path.rstrip('.,:;)')
        if not any(c in path for c in '<>*{}'):
            yield path.split('::')[0].split(':')[0]


@pytest.mark.parametrize('doc', DOCS, ids=lambda p: p.name)
def test_every_path_a_doc_cites_exists(doc):
    missing = [p for p in cited_paths(doc.read_text()) if not (REPO / p).exists()]
    assert not missing, f'{doc.name} cites what is not there: {missing}'


LINK = re.compile(r'\]\(([^)\s#]+)(?:#[^)]*)?\)')


@pytest.mark.parametrize('doc', DOCS, ids=lambda p: p.name)
def test_every_relative_link_of_a_doc_exists(doc):
    targets = [t for t in LINK.findall(doc.read_text()) if '://' not in t]
    missing = [t for t in targets if not (doc.parent / t).exists()]
    assert not missing, f'{doc.name} links to what is not there: {missing}'


@pytest.mark.parametrize('command', [['mower_sim.cli', 'run'], ['mower_sim.cli', 'sweep'],
                                     ['mower_sim.graph.launcher'],
                                     ['mower_sim.reports.report_bag']],
                         ids=' '.join)
def test_every_scenario_is_in_each_commands_help(command):
    from mower_sim.config.files import known_names
    out = subprocess.run([sys.executable, '-m', *command, '--help'], capture_output=True,
                         text=True, check=True).stdout
    words = set(re.findall(r'[\w]+', out))
    assert set(known_names('scenarios')) <= words, out


def third_party_imports(package: str) -> set[str]:
    found = set()
    for path in (REPO / 'src' / package).rglob('*.py'):
        if path.name == 'setup.py':             # the build's (setuptools), not the run's
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                found |= {a.name.split('.')[0] for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                found.add(node.module.split('.')[0])
    return {m for m in found - set(sys.stdlib_module_names) - set(PACKAGES) - {'__future__'}}


@pytest.mark.parametrize('package', PACKAGES)
def test_each_package_xml_declares_what_its_package_imports(package):
    xml = (REPO / 'src' / package / 'package.xml').read_text()
    declared = set(re.findall(r'<(?:exec_)?depend>([^<]+)</', xml))
    needed = set()
    for module in third_party_imports(package):
        if module.endswith(('_msgs', '_srvs', '_interfaces')) or module in ROS_PREFIXES:
            needed.add(module)
        else:
            assert module in ROSDEP, f'{package} imports {module}: give it a rosdep key here'
            needed.add(ROSDEP[module])
    assert needed <= declared, f'{package}/package.xml lacks {sorted(needed - declared)}'


def test_a_bag_holds_every_topic_of_the_contract_but_the_two_the_docs_name():
    from mower_msgs_py import topics
    assert set(topics.QOS) - set(topics.MESSAGE_TYPES) == {'lawn_markers', 'observed'}
    text = ' '.join((REPO / 'docs' / 'bags.md').read_text().split())
    assert 'but `lawn_markers`' in text and '`observed` (the monitor' in text
