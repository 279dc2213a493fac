"""An external plan's file: the positions a planner gave, before the core fits a path to them
(``mower_control.paths.plans.fit_plan``); no rclpy.

A plan file is a YAML list of poses (``[x, y]``, ``[x, y, yaw]`` or ``{x: .., y: ..}``,
optionally under a ``poses:`` key), or a rosbag2 bag folder whose last ``nav_msgs/Path`` is taken
(on a topic named ``plan`` if there is one: a recorded run holds the plan it got and the path it
drove, ``mow_path``), read with the suite's one bag reader (``mower_msgs_py.bags``).
"""

from __future__ import annotations

import os
from typing import Any

import numpy as np
import yaml

from mower_msgs_py.bags import read_messages
from mower_msgs_py.errors import InputFileError


def read_plan_file(path: str) -> np.ndarray:
    """Positions ``(N, 2)`` [m] of the plan file ``path`` (``plan.file``); an
    ``InputFileError`` naming ``plan.file`` and what is wrong otherwise."""
    if os.path.isdir(path):
        return _read_bag_plan(path)
    try:
        with open(path) as f:
            doc = yaml.safe_load(f)
    except OSError as err:
        raise InputFileError(f'plan.file = {path}: {err.strerror}') from None
    except yaml.YAMLError as err:
        raise InputFileError(f'plan.file = {path}: not YAML ({err})') from None
    if isinstance(doc, dict):
        doc = doc.get('poses')
    if not isinstance(doc, list):
        raise InputFileError(f'plan.file = {path}: expected a list of poses (or poses: [...])')
    rows = []
    for i, item in enumerate(doc):
        if isinstance(item, dict) and 'x' in item and 'y' in item:
            rows.append((item['x'], item['y']))
        elif isinstance(item, (list, tuple)) and len(item) in (2, 3):
            rows.append((item[0], item[1]))
        else:
            raise InputFileError(f'plan.file = {path}: pose {i} is {item!r}, not [x, y] or '
                                 '{x: .., y: ..}')
    try:
        return np.array(rows, dtype=float)
    except (TypeError, ValueError):
        raise InputFileError(f'plan.file = {path}: a pose holds something that is not a '
                             'number') from None


def _read_bag_plan(path: str) -> np.ndarray:
    last: dict[bool, Any] = {}                 # on a topic named plan? -> the newest Path
    try:
        for topic, _, msg in read_messages(path, lambda topic, kind: kind == 'nav_msgs/msg/Path'):
            last[topic.rsplit('/', 1)[-1] == 'plan'] = msg
    except InputFileError as err:
        raise InputFileError(f'plan.file = {err}') from None
    if not last:
        raise InputFileError(f'plan.file = {path}: the bag holds no nav_msgs/Path')
    plan = last[True] if True in last else last[False]
    if plan.header.frame_id not in ('', 'odom'):
        raise InputFileError(f'plan.file = {path}: the plan is in frame '
                             f'{plan.header.frame_id!r}, not odom')
    return np.array([(q.pose.position.x, q.pose.position.y) for q in plan.poses], dtype=float)
