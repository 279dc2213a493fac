"""Which reference a run follows (``TrajectoryParams``, the trajectory publisher's parameter
tree) and the dispatcher that builds it: the paper's circle and detour (``references``), a lawn
(``lawn``) or an external plan (``plans``).

The layers: ``references`` holds the path primitives and the paper's two paths; ``path_builder``,
``lawn`` and ``plans`` build on them; this module sits above all of them and nothing below
imports it (``docs/architecture.md``).
"""

from __future__ import annotations

from dataclasses import dataclass

from mower_control import robot
from mower_control.errors import PathError
from mower_control.parameters import check_fields, group, spec
from mower_control.paths.lawn import plan_lawn
from mower_control.paths.lawn_geometry import lawn_geometry
from mower_control.paths.path_params import LawnParams, PlanParams
from mower_control.paths.plans import fit_plan
from mower_control.paths.references import (CircleParams, DetourParams, ReferencePath, circle_path,
                                            detour_path, turn_arc_radius)
from mower_msgs_py.plan_files import read_plan_file


@dataclass(frozen=True)
class TrajectoryParams:
    """Which reference to follow, and its shape."""

    path: str = spec('detour', unit='-', choices=('circle', 'detour', 'lawn', 'path'),
                     description='The reference: the circle (43), the detour, a lawn polygon '
                                 '(lawn.*) or an external plan (plan topic or plan.file).')
    circle: CircleParams = group(CircleParams, description='Circle of eq. (43).')
    detour: DetourParams = group(DetourParams, description='Detour mowing path.')
    lawn: LawnParams = group(LawnParams, description='Lawn polygon and its coverage plan.')
    plan: PlanParams = group(PlanParams, description='Checks and speeds of external plans.')
    track_width: float = robot.track_width()      # checks the turns

    def __post_init__(self) -> None:
        check_fields(self)
        d = self.detour
        half = 0.5 * self.track_width
        if self.path == 'lawn':
            if self.lawn.turn_radius < half:
                raise PathError(f'lawn.turn_radius = {self.lawn.turn_radius} m is below half '
                                f'the track width ({half} m): the inner wheel would have to '
                                'turn backwards')
            lawn_geometry(self.lawn)
        if self.path == 'path' and self.plan.min_turn_radius < half:
            raise PathError(f'plan.min_turn_radius = {self.plan.min_turn_radius} m is below '
                            f'half the track width ({half} m)')
        if self.path != 'detour':
            return
        if d.turn_radius < half:
            raise PathError(f'detour.turn_radius = {d.turn_radius} m is below half the track '
                            f'width ({half} m): the inner wheel would have to turn backwards')
        tightest = turn_arc_radius(d.turn_radius, d.transition_length)
        if tightest < half:
            raise PathError(f'detour.transition_length = {d.transition_length} m makes the arc '
                            f'of a turn of detour.turn_radius = {d.turn_radius} m '
                            f'{tightest:.4g} m, below half the track width ({half} m): the '
                            'inner wheel would have to turn backwards; shorten the transition')


def build_path(params: TrajectoryParams,
               start: tuple[float, float] = (0.0, 0.0)) -> ReferencePath:
    """Build the reference selected by ``params``; an external plan (``path``) is read from
    ``plan.file`` and followed from the point nearest ``start`` (the robot's position)."""
    if params.path == 'circle':
        return circle_path(params.circle)
    if params.path == 'lawn':
        return plan_lawn(params.lawn, 0.5 * params.track_width).path
    if params.path == 'path':
        if not params.plan.file:
            raise PathError('path: path follows the plan topic; offline, give plan.file (a '
                            'YAML list of poses or a bag)')
        return fit_plan(read_plan_file(params.plan.file), params.plan,
                        0.5 * params.track_width, start)
    return detour_path(params.detour)
