"""A node's validated parameter dataclasses, kept in step with its ROS 2 parameters."""

from __future__ import annotations

from typing import Any, Callable

from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node
from rclpy.parameter import Parameter

from mower_control.errors import ParameterError
from mower_control.robot import SHARED_PARAMETERS
from mower_control.parameters import flatten_fields, from_mapping, replace_dotted
from mower_msgs_py.nodes.ros_parameters import (StartupParameterError, changed_values,
                                                declare_fields)


class ParameterSet:
    """Declare the fields of several dataclasses on a node and keep validated copies.

    ``groups`` maps a key to a dataclass type; ``current[key]`` is the validated instance. A
    change through the parameter services is validated in the on-set callback (refused with
    the reason) and applied after it (``on_change(key, new_instance)``).
    """

    def __init__(self, node: Node, groups: dict[str, type],
                 on_change: Callable[[str, Any], None] | None = None) -> None:
        self._names: dict[str, list[str]] = {}
        fields = []
        for key, cls in groups.items():
            flat = list(flatten_fields(cls))
            self._names[key] = [f.name for f in flat]
            fields += flat
        values = declare_fields(node, fields)
        unknown = sorted(set(node._parameter_overrides) - set(node._parameters)
                         - set(SHARED_PARAMETERS))
        if unknown:
            raise StartupParameterError(
                f'{node.get_name()}: unknown parameter {unknown[0]} = '
                f'{node._parameter_overrides[unknown[0]].value!r} (not declared by this node;'
                f' a typo?)')
        self.current: dict[str, Any] = {}
        for key, cls in groups.items():
            try:
                self.current[key] = from_mapping(cls, {n: values[n] for n in self._names[key]})
            except ParameterError as err:
                raise StartupParameterError(f'{node.get_name()}: {err}') from None
        self._pending: dict[str, Any] = {}
        self._on_change = on_change
        node.add_on_set_parameters_callback(self._validate)
        node.add_post_set_parameters_callback(self._apply)

    def _validate(self, parameters: list[Parameter]) -> SetParametersResult:
        changes = changed_values(parameters)
        pending = {}
        try:
            for key, names in self._names.items():
                mine = {n: v for n, v in changes.items() if n in names}
                if mine:
                    pending[key] = replace_dotted(self.current[key], mine)
        except ParameterError as err:
            return SetParametersResult(successful=False, reason=str(err))
        self._pending = pending
        return SetParametersResult(successful=True)

    def _apply(self, parameters: list[Parameter]) -> None:
        pending, self._pending = self._pending, {}
        for key, value in pending.items():
            self.current[key] = value
            if self._on_change is not None:
                self._on_change(key, value)
