"""Parameters of the lawn and external-plan path kinds (``lawn.*``, ``plan.*``).

Apart from their planners (``lawn.py``, ``plans.py``): plain validated dataclasses that
``trajectory.TrajectoryParams`` holds and the planners read.

``RENAMED`` lists a class's old parameter names (old -> new): each is still read, with a
warning, for one release (``mower_control.parameters.from_mapping`` and the nodes'
``ParameterSet``). ``max_wheel_speed`` became ``max_ground_speed``: it is a ground speed in m/s,
where the kinematic controller's ``max_wheel_speed`` is a wheel's angular speed in rad/s;
``headland_passes`` became ``headland_rings`` (one word, stripe, for a straight run of the cut).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

from mower_control.errors import PathError
from mower_control.parameters import check_fields, spec


@dataclass(frozen=True)
class LawnParams:
    """A lawn polygon, its keep-out zones and how to mow it (``lawn.*``)."""

    boundary: str = spec('', unit='m', description='Outer boundary: vertices "x y, x y, ..." in '
                                                   'the odom frame (at least three).')
    keep_outs: str = spec('', unit='m', description='Keep-out zones (trees, beds): polygons '
                                                    '"x y, x y, ...", separated by ";".')
    cutting_width: float = spec(0.35, unit='m', low=1e-3, high=10.0,
                                description='Width of the cut of one stripe.')
    overlap: float = spec(0.05, unit='m', low=0.0, high=10.0,
                          description='Overlap of neighbouring stripes; spacing = '
                                      'cutting_width - overlap.')
    auto_stripe_angle: bool = spec(True, unit='-',
                                   description='Choose the stripe angle of the shortest '
                                               'mission; false = stripe_angle.')
    stripe_angle: float = spec(0.0, unit='rad', low=-2 * math.pi, high=2 * math.pi,
                               description='Direction of the stripes (with auto off).')
    start_x: float = spec(0.0, unit='m', low=-1e5, high=1e5, description='Start pose, x.')
    start_y: float = spec(0.0, unit='m', low=-1e5, high=1e5, description='Start pose, y.')
    start_yaw: float = spec(0.0, unit='rad', low=-2 * math.pi, high=2 * math.pi,
                            description='Start pose, heading.')
    robot_width: float = spec(0.4, unit='m', low=1e-3, high=10.0,
                              description='Overall width of the robot (wheels included).')
    clearance: float = spec(0.05, unit='m', low=0.0, high=10.0,
                            description='Margin kept between the robot and the lawn edge or a '
                                        'keep-out zone (beyond half its width).')
    turn_radius: float = spec(0.25, unit='m', low=1e-3, high=100.0,
                              description='Radius of the turns and rounded corners; at least '
                                          'half the track width.')
    turn_shape: str = spec('auto', unit='-', choices=('auto', 'half_circle'),
                           description='auto: half turns where the spacing is at least 2 '
                                       'turn_radius, omega turns where it is less; '
                                       'half_circle: half turns only.')
    headland_width: float = spec(0.0, unit='m', low=0.0, high=100.0,
                                 description='Distance of the stripes from the free '
                                             'space\'s edge; 0 = what the turns need: '
                                             'ahead of the stripe ends, and beside an '
                                             'edge the stripes run along, what their '
                                             'loops need aside.')
    headland_rings: int = spec(-1, unit='-', low=-1, high=100,
                               description='Headland rings around the edge and the keep-out '
                                           'zones; -1 = as many as close the gap to the '
                                           'stripes.')
    line_speed: float = spec(0.1, unit='m/s', low=1e-6, high=10.0,
                             description='Speed along the passes and straight transfers.')
    turn_speed: float = spec(0.05, unit='m/s', low=1e-6, high=10.0,
                             description='Speed in turns and rounded corners.')
    max_acceleration: float = spec(0.05, unit='m/s^2', low=1e-6, high=100.0,
                                   description='Bound of the reference acceleration.')
    transition_length: float = spec(0.1, unit='m', low=0.0, high=10.0,
                                    description='Clothoid length between a straight and a '
                                                'curve (0 = curvature steps).')
    max_ground_speed: float = spec(0.8, unit='m/s', low=1e-3, high=100.0,
                                   description='Fastest ground speed of a wheel: the path '
                                               'speed falls with curvature to keep the outer '
                                               'wheel below it.')
    RENAMED: ClassVar[dict[str, str]] = {'max_wheel_speed': 'max_ground_speed',
                                         'headland_passes': 'headland_rings'}

    def __post_init__(self) -> None:
        check_fields(self)
        if self.overlap >= self.cutting_width:
            raise PathError(f'lawn.overlap = {self.overlap} m must be below lawn.cutting_width '
                            f'= {self.cutting_width} m (the spacing of the stripes is their '
                            'difference)')

    @property
    def spacing(self) -> float:
        """Distance between neighbouring stripes [m]."""
        return self.cutting_width - self.overlap

    @property
    def inflation(self) -> float:
        """Distance kept by the robot's centre from the edge and the keep-out zones [m]."""
        return 0.5 * self.robot_width + self.clearance


@dataclass(frozen=True)
class PlanParams:
    """Checks and speed profile of an external plan (``plan.*``)."""

    file: str = spec('', unit='-', description='Plan to follow from the start: a YAML list '
                                               'of poses or a bag holding a nav_msgs/Path; '
                                               'empty = wait for one on the plan topic.')
    frame_id: str = spec('odom', unit='-', description='Frame a plan must be given in.')
    max_pose_spacing: float = spec(1.0, unit='m', low=1e-3, high=1e3,
                                   description='Largest distance between consecutive poses; '
                                               'a longer step is refused as a jump.')
    min_turn_radius: float = spec(0.2, unit='m', low=1e-3, high=1e3,
                                  description='Tightest turn accepted; at least half the '
                                              'track width.')
    max_start_distance: float = spec(0.5, unit='m', low=0.0, high=1e4,
                                     description='A plan farther than this from the robot '
                                                 'is refused (it would start with a jump).')
    line_speed: float = spec(0.1, unit='m/s', low=1e-6, high=10.0,
                             description='Speed along the plan.')
    max_lateral_acceleration: float = spec(0.05, unit='m/s^2', low=1e-6, high=100.0,
                                           description='Speed in arcs: v^2 / r at most this.')
    max_acceleration: float = spec(0.05, unit='m/s^2', low=1e-6, high=100.0,
                                   description='Bound of the reference acceleration.')
    max_ground_speed: float = spec(0.8, unit='m/s', low=1e-3, high=100.0,
                                   description='Fastest ground speed of a wheel.')
    RENAMED: ClassVar[dict[str, str]] = {'max_wheel_speed': 'max_ground_speed'}

    def __post_init__(self) -> None:
        check_fields(self)
