"""The rules of docs/architecture.md, read from the source (every import, also inside
functions): one direction between the packages, rclpy in nodes only, messages at the edge,
no import circle, the path modules in layers, each subpackage importing only the parts below
it."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ('mower_msgs_py', 'mower_control', 'mower_sim')      # each imports only those before
MESSAGE_PACKAGES = ('builtin_interfaces', 'diagnostic_msgs', 'geometry_msgs', 'lifecycle_msgs',
                    'nav_msgs', 'rcl_interfaces', 'sensor_msgs', 'std_msgs', 'std_srvs',
                    'tf2_msgs', 'visualization_msgs')
RCLPY_OUTSIDE_NODES = {'mower_sim.graph.launcher'}        # hosts the monitor node
MESSAGES_OUTSIDE_NODES = {'mower_msgs_py.convert'}
# Rule 5: each path module (of mower_control.paths) and the path modules it may import.
PATH_LAYERS = {
    'references': set(),
    'path_params': set(),
    'path_builder': {'references'},
    'lawn_geometry': {'path_builder', 'path_params'},
    'lawn_routing': {'references', 'path_builder', 'lawn_geometry'},
    'lawn_headland': {'path_builder', 'path_params', 'lawn_geometry'},
    'lawn': {'references', 'path_builder', 'path_params', 'lawn_geometry', 'lawn_routing',
             'lawn_headland'},
    'plans': {'references', 'path_builder', 'path_params'},
    'trajectory': {'references', 'path_builder', 'path_params', 'lawn', 'lawn_geometry', 'plans'},
}
# Rule 6: each subpackage and the subpackages of its own package it may import. "base" is the
# package's modules outside any subpackage (mower_sim's ``command``); "*" is everything.
SUBPACKAGES = {
    'mower_control': {
        'base': {'base'},
        'laws': {'base'},
        'paths': {'base'},
        'estimation': {'base'},
        'supervision': {'base', 'laws', 'paths', 'estimation'},
        'nodes': {'*'},
    },
    'mower_sim': {
        'base': {'base'},
        'plant': {'base'},
        'records': {'base'},
        'config': {'base', 'plant'},
        'offline': {'base', 'plant', 'config'},
        'reports': {'base', 'plant', 'config', 'records', 'offline'},
        'calibration': {'base', 'records', 'reports'},
        'nodes': {'base', 'plant', 'config', 'records'},
        'graph': {'base', 'plant', 'config', 'records', 'offline', 'reports', 'nodes'},
        'studies': {'base', 'plant', 'config', 'records', 'offline', 'reports', 'graph'},
    },
}
TOP_MODULES = {'mower_sim.cli'}                         # ``mower-sim``: may import any part


def modules(root: Path = ROOT / 'src') -> dict[str, Path]:
    """Every module of the three packages, by dotted name."""
    found = {}
    for package in PACKAGES:
        for path in (root / package / package).rglob('*.py'):
            parts = path.relative_to(root / package).with_suffix('').parts
            if parts[-1] == '__init__':
                parts = parts[:-1]
            found['.'.join(parts)] = path
    return found


def imports(path: Path) -> set[str]:
    """Every absolute import of a module, at any depth: the modules and the names imported
    from them (``from a import b`` gives ``a`` and ``a.b``)."""
    out = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            out.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out.add(node.module)
            out.update(f'{node.module}.{alias.name}' for alias in node.names)
    return out


def top(name: str) -> str:
    return name.split('.', 1)[0]


def internal_graph(found: dict[str, Path]) -> dict[str, set[str]]:
    return {name: {m for m in imports(path) if m in found and m != name}
            for name, path in found.items()}


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan, iterative)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found = []
    for root in sorted(graph):
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = len(index)
        stack.append(root)
        on_stack.add(root)
        while work:
            v, children = work[-1]
            w = next(children, None)
            if w is not None:
                if w not in index:
                    index[w] = low[w] = len(index)
                    stack.append(w)
                    on_stack.add(w)
                    work.append((w, iter(sorted(graph[w]))))
                elif w in on_stack:
                    low[v] = min(low[v], index[w])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[v])
            if low[v] == index[v]:
                component = []
                while True:
                    w = stack.pop()
                    on_stack.discard(w)
                    component.append(w)
                    if w == v:
                        break
                if len(component) > 1:
                    found.append(sorted(component))
    return found


def in_nodes(name: str) -> bool:
    return '.nodes.' in name + '.'


FOUND = modules()


def test_the_rules_see_every_module():
    # The checks below are only as good as the modules they read.
    assert {'mower_control.paths.references', 'mower_control.nodes.motor_controller',
            'mower_sim.graph.launcher', 'mower_msgs_py.convert',
            'mower_control.estimation.filter'} <= set(FOUND)
    assert any(top(m) == 'rclpy' for m in imports(FOUND['mower_control.nodes.motor_controller']))


@pytest.mark.parametrize('package', PACKAGES)
def test_imports_go_one_way_between_the_packages(package):
    allowed = set(PACKAGES[:PACKAGES.index(package) + 1])
    wrong = {name: sorted(m for m in imports(path) if top(m) in PACKAGES and top(m) not in allowed)
             for name, path in FOUND.items() if top(name) == package}
    assert not {k: v for k, v in wrong.items() if v}


def test_only_nodes_import_rclpy():
    wrong = sorted(name for name, path in FOUND.items()
                   if any(top(m) == 'rclpy' for m in imports(path))
                   and not in_nodes(name) and name not in RCLPY_OUTSIDE_NODES)
    assert not wrong, f'rclpy outside a nodes/ folder: {wrong}'


def test_messages_are_imported_at_the_edge_only():
    wrong = sorted(name for name, path in FOUND.items()
                   if any(top(m) in MESSAGE_PACKAGES for m in imports(path))
                   and not in_nodes(name) and name not in MESSAGES_OUTSIDE_NODES)
    assert not wrong, f'ROS messages outside the nodes and convert: {wrong}'


def test_there_is_no_import_circle():
    assert cycles(internal_graph(FOUND)) == []


def test_the_circle_check_finds_a_circle():
    # The check itself, on a made-up graph: a -> b -> c -> a, and d alone.
    graph = {'a': {'b'}, 'b': {'c'}, 'c': {'a'}, 'd': {'a'}}
    assert cycles(graph) == [['a', 'b', 'c']]
    assert cycles({'a': {'b'}, 'b': set()}) == []


@pytest.mark.parametrize('module', sorted(PATH_LAYERS))
def test_the_path_modules_import_only_the_layers_below(module):
    name = f'mower_control.paths.{module}'
    used = {m.rsplit('.', 1)[1] for m in internal_graph(FOUND)[name]
            if m.rsplit('.', 1)[0] == 'mower_control.paths'}
    assert used <= PATH_LAYERS[module], sorted(used - PATH_LAYERS[module])


def part(name: str) -> str:
    """The subpackage of a module of mower_control or mower_sim, or "base"."""
    parts = name.split('.')
    if len(parts) > 1 and parts[1] in SUBPACKAGES[parts[0]]:
        return parts[1]
    return 'base'


def wrong_imports(graph: dict[str, set[str]], package: str) -> dict[str, list[str]]:
    """Per module of ``package``, its imports of a part of the package its part may not use."""
    rules = SUBPACKAGES[package]
    wrong = {}
    for name, used in graph.items():
        if top(name) != package or name in TOP_MODULES or '*' in rules[part(name)]:
            continue
        bad = sorted(m for m in used if top(m) == package and m not in TOP_MODULES
                     and part(m) != part(name) and part(m) not in rules[part(name)])
        if bad:
            wrong[name] = bad
    return wrong


def test_every_subpackage_has_its_rule():
    for package, rules in SUBPACKAGES.items():
        folders = {p.name for p in (ROOT / 'src' / package / package).iterdir()
                   if (p / '__init__.py').is_file()}
        assert folders == set(rules) - {'base'}, package


@pytest.mark.parametrize('package', sorted(SUBPACKAGES))
def test_each_subpackage_imports_only_the_parts_below_it(package):
    assert wrong_imports(internal_graph(FOUND), package) == {}


def test_the_subpackage_check_finds_an_import_upwards():
    # The check itself: the laws importing a supervisor, the plant importing the launcher.
    graph = {'mower_control.laws.eso': {'mower_control.supervision.guards'},
             'mower_sim.plant.plant': {'mower_sim.graph.launcher', 'mower_sim.command'},
             'mower_sim.cli': {'mower_sim.graph.launcher'}}
    assert wrong_imports(graph, 'mower_control') == {
        'mower_control.laws.eso': ['mower_control.supervision.guards']}
    assert wrong_imports(graph, 'mower_sim') == {
        'mower_sim.plant.plant': ['mower_sim.graph.launcher']}
