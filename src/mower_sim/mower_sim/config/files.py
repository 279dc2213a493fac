"""Scenario and profile YAML files, in the ROS 2 parameter-file form the nodes read.

A file maps node names to ``ros__parameters``; ``/**`` holds values shared by every node that
declares them (wheel_radius, track_width, motor_rate, ...). ``mower-sim`` and the node graph
read the very same files. Files are merged in order: profile, scenario, extra ``--params``
files, then ``--set node.key=value`` overrides; a later value wins (``_merge``). Files are read
as rcl reads them (``param_yaml``).
"""

from __future__ import annotations

import argparse
import dataclasses
import os
from pathlib import Path
from typing import Any, Iterable, Mapping

from mower_control.errors import ParameterError, did_you_mean
from mower_control.excitation import ExcitationParams
from mower_control.supervision.node_settings import controller_groups
from mower_control.parameters import (check_fields, flatten_fields, flatten_values, from_mapping,
                                      spec)
from mower_sim.config import param_yaml
from mower_sim.config.layouts import GRAPH
from mower_sim.plant.plant import PLANT_GROUPS

SHARED = '/**'
ROS_BUILTIN = {'use_sim_time'}   # declared by rclpy itself, not by our dataclasses


@dataclasses.dataclass(frozen=True)
class SimSettings:
    """What a scenario runs and how it is scored (the ``mower_sim`` block)."""

    kind: str = spec('tracking', unit='-', choices=('tracking', 'motor', 'calibrate'),
                     description='A tracking run of the whole cascade, speed loops alone, or '
                                 'the calibration run (motor_exciter, open loop).')
    duration: float = spec(0.0, unit='s', low=0.0, high=1e6,
                           description='Simulated time; 0 = until the mission is complete.')
    controllers: str = spec('PID,EERL,FPRRL,IFPRRL', unit='-',
                            description='Speed laws run side by side (motor scenarios).')
    setpoint: float = spec(2.0, unit='rad/s', low=-1e3, high=1e3,
                           description='Speed step target (motor scenarios).')
    recovery_band: float = spec(0.01, unit='rad/s', low=0.0, high=1e3,
                                description='Band of the recovery time after the step (42).')
    jitter_start: float = spec(1.5, unit='s', low=0.0, high=1e6,
                               description='Start of the steady window of the jitter (motor).')
    jitter_end: float = spec(2.5, unit='s', low=0.0, high=1e6,
                             description='End of the steady window of the jitter (motor).')
    position_band: float = spec(0.01, unit='m', low=0.0, high=100.0,
                                description='Band of the x and y settle times.')
    heading_band: float = spec(0.01, unit='rad', low=0.0, high=10.0,
                               description='Band of the heading settle time.')

    def __post_init__(self) -> None:
        check_fields(self)
        from mower_control.laws.reaching_laws import LAW_CODES
        for law in self.law_list:
            if law not in LAW_CODES:
                raise ParameterError(f'controllers = {self.controllers!r}: {law!r} is not one '
                                     f'of {", ".join(LAW_CODES)}')

    @property
    def law_list(self) -> list[str]:
        return [c.strip() for c in self.controllers.split(',') if c.strip()]


# Executable -> its parameter groups (the component's, then 'node'): the nodes' own table.
GROUPS: dict[str, dict[str, type]] = {**controller_groups(), 'sim_plant': PLANT_GROUPS}
# Node name (its block in the parameter files) -> the dataclass its parameters build (the
# component's); 'mower_sim' holds the offline simulator's own settings.
NODES: dict[str, type] = {
    **{n.name: next(cls for key, cls in GROUPS[n.executable].items() if key != 'node')
       for n in GRAPH},
    'mower_sim': SimSettings,
    'motor_exciter': ExcitationParams,      # the calibrate scenario's node
}
# Node name -> the dataclass of its node-level settings (declared beside the component's).
NODE_SETTINGS: dict[str, type] = {n.name: GROUPS[n.executable]['node'] for n in GRAPH}


def declared_names(node: str) -> set[str]:
    """Every parameter name a node declares (component and node settings)."""
    names = {f.name for f in flatten_fields(NODES[node])}
    if node in NODE_SETTINGS:
        names |= {f.name for f in flatten_fields(NODE_SETTINGS[node])}
    return names


MOTOR_NODES = ('left_motor_controller', 'right_motor_controller')
ESTIMATOR = 'pose_estimator'


def sensing_enabled(config: 'Config') -> bool:
    """True when the simulated plant publishes sensors, not its pose (the estimator runs)."""
    return bool(config.build('sim_plant').sensing.enabled)


def config_dir() -> Path:
    """The folder holding ``profiles/`` and ``scenarios/``.

    ``MOWER_CONFIG_DIR`` wins; then the repository's ``config/`` (a source checkout); then
    ``share/mower_sim/config`` of an installed workspace.
    """
    env = os.environ.get('MOWER_CONFIG_DIR')
    if env:
        return Path(env)
    source = Path(__file__).resolve().parents[4] / 'config'
    if (source / 'profiles').is_dir():
        return source
    from ament_index_python.packages import get_package_share_directory
    return Path(get_package_share_directory('mower_sim')) / 'config'


def known_names(kind: str) -> list[str]:
    """The profiles or scenarios (``kind``: 'profiles', 'scenarios') of the config folder."""
    return sorted(f.stem for f in (config_dir() / kind).glob('*.yaml'))


def scenario_help(default: str | None = None) -> str:
    """A command line's help for a scenario argument: every scenario of the config folder."""
    names = [f'{n} (default)' if n == default else n for n in known_names('scenarios')]
    return f'one of {", ".join(names)}, or a YAML file'


def resolve(kind: str, name: str) -> Path:
    """Path of a profile or scenario given by name (``realizable``) or by file path."""
    p = Path(name)
    if p.suffix in ('.yaml', '.yml') and p.exists():
        return p
    candidate = config_dir() / kind / f'{name}.yaml'
    if not candidate.exists():
        known = known_names(kind)
        raise ParameterError(f'no {kind[:-1]} {name!r}{did_you_mean(name, known)}: known are '
                             f'{", ".join(known)}')
    return candidate


def flatten(mapping: Mapping[str, Any], prefix: str = '') -> dict[str, Any]:
    """Nested mappings as ``{dotted.key: value}`` (a parameter block, a run's summary)."""
    out: dict[str, Any] = {}
    for key, value in mapping.items():
        name = f'{prefix}{key}'
        if isinstance(value, Mapping):
            out.update(flatten(value, name + '.'))
        else:
            out[name] = value
    return out


def read_parameter_file(path: Path) -> dict[str, dict[str, Any]]:
    """``{node_name: {dotted_param: value}}`` of one ROS 2 parameter file.

    Read as rcl reads it (``param_yaml``: ``1e3`` is a double), and refusing what rcl's parser
    refuses too (YAML aliases), so a file that works here works with ``--params-file``.
    """
    doc = param_yaml.load(param_yaml.read_text(path), str(path))
    if doc is None or doc == {}:
        raise ParameterError(f'{path}: the parameter file is empty (no node\'s parameters in '
                             'it): a wrong file, or one not saved?')
    if not isinstance(doc, Mapping):
        raise ParameterError(f'{path}: expected node names at the top level')
    out: dict[str, dict[str, Any]] = {}
    for node, body in doc.items():
        node = str(node)
        if not isinstance(body, Mapping) or set(body) != {'ros__parameters'}:
            raise ParameterError(f'{path}: {node} must hold exactly "ros__parameters:"')
        if node != SHARED and node.lstrip('/') not in NODES:
            raise ParameterError(f'{path}: unknown node {node!r}'
                                 f'{did_you_mean(node.lstrip("/"), NODES)}; known are '
                                 f'{", ".join(sorted(NODES))}')
        out[node if node == SHARED else node.lstrip('/')] = flatten(body['ros__parameters'])
    return out


def parse_set(item: str) -> tuple[str, str, Any]:
    """``node.key=value`` -> (node, key, value); ``motors.`` means both motor controllers and
    a key without a node is shared (``/**``)."""
    shown = item if len(item) <= 80 else f'{item[:60]}... ({len(item)} characters)'
    if '=' not in item:
        raise ParameterError(f'--set {shown!r}: expected node.key=value')
    key, raw = item.split('=', 1)
    value = param_yaml.load(raw, f'--set {shown}') if raw.strip() else ''
    head, _, rest = key.partition('.')
    if head in NODES or head == 'motors':
        return head, rest, value
    return SHARED, key, value


@dataclasses.dataclass
class Config:
    """The merged parameters of every node, and the files they came from."""

    values: dict[str, dict[str, Any]]
    files: list[Path]

    def node_values(self, node: str) -> dict[str, Any]:
        """The dotted parameters of ``node``: its shared values plus its own (own win).

        In a simulation the robot starts where the plant puts it: the pose estimator's
        initial pose, where the files do not give it, is ``sim_plant``'s (on a robot it is the
        dock's, given in the estimator's own block)."""
        declared = declared_names(node)
        merged = {k: v for k, v in self.values.get(SHARED, {}).items() if k in declared}
        if node == ESTIMATOR:
            plant = self.values.get('sim_plant', {})
            for key in ('initial_x', 'initial_y', 'initial_yaw'):
                if key in plant:
                    merged[key] = plant[key]
        merged.update(self.values.get(node, {}))
        return merged

    def _split(self, node: str) -> tuple[dict[str, Any], dict[str, Any]]:
        values = self.node_values(node)
        settings = ({f.name for f in flatten_fields(NODE_SETTINGS[node])}
                    if node in NODE_SETTINGS else set())
        return ({k: v for k, v in values.items() if k not in settings},
                {k: v for k, v in values.items() if k in settings})

    def build(self, node: str) -> Any:
        """The validated component parameters of ``node``."""
        try:
            return from_mapping(NODES[node], self._split(node)[0])
        except ParameterError as err:
            raise ParameterError(f'{node}: {err}') from None

    def build_settings(self, node: str) -> Any:
        """The validated node-level settings of ``node``."""
        try:
            return from_mapping(NODE_SETTINGS[node], self._split(node)[1])
        except ParameterError as err:
            raise ParameterError(f'{node}: {err}') from None

    def ros_parameters(self, node: str) -> dict[str, Any]:
        """Every declared parameter of ``node`` with its validated value (typed as declared)."""
        out = flatten_values(self.build(node))
        if node in NODE_SETTINGS:
            out.update(flatten_values(self.build_settings(node)))
        return out

    def check(self) -> None:
        """Validate every node, and refuse shared values that no node declares."""
        declared = set(ROS_BUILTIN)
        for node in NODES:
            declared |= declared_names(node)
            self.build(node)
            if node in NODE_SETTINGS:
                self.build_settings(node)
        for key in self.values.get(SHARED, {}):
            if key not in declared:
                raise ParameterError(f'{SHARED}: unknown shared parameter {key!r}'
                                     f'{did_you_mean(key, declared)}')


def add_config_arguments(parser: argparse.ArgumentParser,
                         profile_default: str | None = 'realizable',
                         profile_help: str = 'paper or realizable (default)') -> None:
    """The options that choose a run's parameters, alike in every command: ``--profile``,
    ``--params`` files and ``--set`` overrides (merged by ``load_config``)."""
    parser.add_argument('--profile', default=profile_default, help=profile_help)
    parser.add_argument('--params', action='append', default=[], metavar='FILE',
                        help='extra ROS 2 parameter file (repeatable; a later one wins)')
    parser.add_argument('--set', action='append', default=[], metavar='NODE.PARAM=VALUE',
                        help='override one parameter (repeatable; "motors." = both motor '
                             'controllers; a later value wins)')


def _merge(values: dict[str, dict[str, Any]], later: dict[str, dict[str, Any]]) -> None:
    """Merge a later source into ``values``: a later value wins. A shared (``/**``) value of
    a later source also wins over the node blocks of earlier ones; within one source a node's
    own block wins over ``/**``, as in a ROS 2 parameter file."""
    for key in later.get(SHARED, {}):
        for node, body in values.items():
            if node != SHARED:
                body.pop(key, None)
    for node, body in later.items():
        values.setdefault(node, {}).update(body)


def load_config(scenario: str, profile: str = 'realizable',
                params_files: Iterable[str] = (), sets: Iterable[str] = ()) -> Config:
    """Merge profile, scenario, extra files and overrides; validate everything."""
    files = [resolve('profiles', profile), resolve('scenarios', scenario)]
    files += [Path(p) for p in params_files]
    values: dict[str, dict[str, Any]] = {}
    for path in files:
        _merge(values, read_parameter_file(path))
    for item in sets:
        node, key, value = parse_set(item)
        if node == SHARED and not any(key in declared_names(n) for n in NODES):
            everything = {k for n in NODES for k in declared_names(n)}
            raise ParameterError(f'--set {item}: no node declares {key!r}'
                                 f'{did_you_mean(key, everything)}; write node.{key}=... '
                                 'to set one node')
        targets = MOTOR_NODES if node == 'motors' else (node,)
        for target in targets:
            _merge(values, {target: {key: value}})
    config = Config(values, files)
    config.check()
    return config
