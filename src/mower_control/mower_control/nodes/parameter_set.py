"""A node's validated parameter dataclasses, kept in step with its ROS 2 parameters.

A live change (SetParameters) is validated as a parameter file is, with two rules more: an
integer for a double is taken as that double (the rule of every entry point), and a safety
limit (a field declared with ``limit=True``: the voltage clamp, the timeouts, the tracking and
plausibility bounds) may only be tightened; loosening it or switching it off is refused with
the rule's name and takes a restart with a parameter file.
"""

from __future__ import annotations

from typing import Any, Callable

from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node
from rclpy.parameter import Parameter

from mower_control.errors import ParameterError
from mower_control.robot import SHARED_PARAMETERS
from mower_control.parameters import (flatten_fields, from_mapping, loosened, renamed_fields,
                                      renamed_message, replace_dotted)
from mower_msgs_py.nodes.ros_parameters import (StartupParameterError, as_doubles,
                                                changed_values, declare_fields)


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
        self._doubles = {f.name for f in fields if f.kind is float}
        self._limits = {f.name for f in fields if f.limit}
        self.current: dict[str, Any] = {}
        self._read(node, groups, fields)
        self._pending: dict[str, Any] = {}
        self._on_change = on_change
        self._node = node
        self._pre = lambda parameters: as_doubles(parameters, self._doubles)
        node.add_pre_set_parameters_callback(self._pre)
        node.add_on_set_parameters_callback(self._validate)
        node.add_post_set_parameters_callback(self._apply)

    def _read(self, node: Node, groups: dict[str, type], fields: list) -> None:
        for cls in groups.values():
            _read_old_names(node, renamed_fields(cls))
        values = declare_fields(node, fields)
        unknown = sorted(set(node._parameter_overrides) - set(node._parameters)
                         - set(SHARED_PARAMETERS))
        if unknown:
            raise StartupParameterError(
                f'{node.get_name()}: unknown parameter {unknown[0]} = '
                f'{node._parameter_overrides[unknown[0]].value!r} (not declared by this node;'
                f' a typo?)')
        for key, cls in groups.items():
            try:
                self.current[key] = from_mapping(cls, {n: values[n] for n in self._names[key]})
            except ParameterError as err:
                raise StartupParameterError(f'{node.get_name()}: {err}') from None

    def _validate(self, parameters: list[Parameter]) -> SetParametersResult:
        changes = changed_values(parameters)
        pending = {}
        try:
            for key, names in self._names.items():
                mine = {n: v for n, v in changes.items() if n in names}
                if mine:
                    pending[key] = replace_dotted(self.current[key], mine)
                    for name in sorted(self._limits.intersection(mine)):
                        old = self._value(key, name)
                        reason = loosened(name, old, mine[name])
                        if reason is not None:
                            raise ParameterError(reason)
        except ParameterError as err:
            return SetParametersResult(successful=False, reason=str(err))
        self._pending = pending
        return SetParametersResult(successful=True)

    def _value(self, key: str, dotted: str) -> Any:
        value = self.current[key]
        for part in dotted.split('.'):
            value = getattr(value, part)
        return value

    def _apply(self, parameters: list[Parameter]) -> None:
        pending, self._pending = self._pending, {}
        for key, value in pending.items():
            self.current[key] = value
            if self._on_change is not None:
                self._on_change(key, value)

    def release(self) -> None:
        """Stop following changes (a managed node's cleanup). The parameters stay declared,
        with their values: a read-only one cannot be undeclared in rclpy, and the next
        configure reads and validates them all again (``declare_fields``)."""
        node = self._node
        node.remove_pre_set_parameters_callback(self._pre)
        node.remove_on_set_parameters_callback(self._validate)
        node.remove_post_set_parameters_callback(self._apply)


def _read_old_names(node: Node, renamed: dict[str, str]) -> None:
    """A parameter file's old name of a renamed parameter is read as the new name, with a
    warning (for one release: ``RENAMED`` in the dataclasses); both at once are refused."""
    overrides = node._parameter_overrides
    for old, new in renamed.items():
        if old not in overrides:
            continue
        if new in overrides:
            raise StartupParameterError(f'{node.get_name()}: {old} and {new} are one parameter '
                                        f'(renamed {new}): give it once')
        node.get_logger().warning(renamed_message(old, new))
        overrides[new] = Parameter(new, value=overrides.pop(old).value)
