"""A managed (lifecycle) node of the control path: configured, activated and deactivated by a
manager, as ros2_control's controllers and Nav2's servers are.

``ManagedNode`` is an ``rclpy.lifecycle.LifecycleNode`` (the standard ``~/change_state``,
``~/get_state``, ``~/get_available_transitions`` services and ``~/transition_event``). A node
built on it gives four hooks:

- ``configure()``: read and validate its parameters, build its law and supervisor, create its
  publishers, subscriptions and timers. A refused parameter raises ``ValueError`` (a
  ``StartupParameterError``) naming it: the transition fails, the reason is logged and kept
  for ``/diagnostics``, everything made so far is released and the node stays
  ``unconfigured``.
- ``activate()`` / ``deactivate()``: what starting and stopping the control output means for
  it (a motor controller answers its encoder samples from ``activate``; at ``deactivate`` it
  sends exactly 0 V once and answers nothing more). ``self.active`` gates the outputs.
- ``release()``: forget what ``configure`` built (the entities themselves are destroyed here).

``cleanup`` and ``shutdown`` destroy every publisher, subscription, timer, service and client
``configure`` created and drop the node's queued observer messages; its parameters keep their
values (rclpy cannot undeclare a read-only one) and are read and validated again by the next
``configure``. Unconfigured, the node refuses every parameter change.
The lifecycle state is on ``/diagnostics`` (``lifecycle_state``) from construction on.

``autostart`` (a read-only parameter, default true) configures and activates the node as it is
built, so ``ros2 run`` starts a working node as before and a refused parameter ends the process
with code 2; ``mower-launch`` sets it false where it drives the transitions itself, in order.
"""

from __future__ import annotations

import traceback
from typing import Any, Callable

from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
from rclpy.lifecycle import LifecycleNode, LifecycleState, TransitionCallbackReturn
from rclpy.parameter import Parameter

from mower_msgs_py.levels import Level
from mower_msgs_py.nodes import diagnostics
from mower_msgs_py.nodes.ros_parameters import StartupParameterError

SUCCESS, FAILURE = TransitionCallbackReturn.SUCCESS, TransitionCallbackReturn.FAILURE
Report = tuple[Level, str, dict[str, Any]]


class ManagedNode(LifecycleNode):
    """A lifecycle node whose ``configure`` builds everything and ``cleanup`` releases it."""

    params: Any = None            # the node's ParameterSet, from configure to cleanup

    def __init__(self, name: str, transport: Any, **kwargs: Any) -> None:
        super().__init__(name, **kwargs)
        self.transport = transport
        self.active = False
        self.configured = False
        self.failure = ''                 # why the last configure failed
        self.faulted = False              # ... and it was the node's fault, not a parameter's
        self._configuring = False
        self._made: dict[str, list] = {}
        self.autostart = bool(self.declare_parameter(
            'autostart', True, ParameterDescriptor(
                description='configure and activate at start (false: a manager does, '
                            'through ~/change_state)', read_only=True)).value)
        self.diagnostics = diagnostics.Diagnostics(self, self._lifecycle_report)
        # Unconfigured, no parameter may change: configure validates the values as a file's,
        # and a live change (which may only tighten a safety limit) needs a configured node.
        self.add_on_set_parameters_callback(self._refuse_unconfigured)

    # -- the hooks ----------------------------------------------------------------------------
    def configure(self) -> None:
        raise NotImplementedError

    def activate(self) -> None:
        pass

    def deactivate(self) -> None:
        pass

    def release(self) -> None:
        pass

    def report(self) -> Report:
        raise NotImplementedError

    # -- start ---------------------------------------------------------------------------------
    def bring_up(self) -> None:
        """The end of a node's constructor: with ``autostart``, configure and activate now
        (a refused parameter raises ``StartupParameterError``, as a plain node's would)."""
        if not self.autostart:
            self.get_logger().info('unconfigured: waiting for configure (~/change_state)')
            return
        self.trigger_configure()
        if not self.configured:
            raise (RuntimeError if self.faulted else StartupParameterError)(self.failure)
        self.trigger_activate()

    def state_label(self) -> str:
        return str(self._state_machine.current_state[1])

    # -- transitions ---------------------------------------------------------------------------
    def on_configure(self, state: LifecycleState) -> TransitionCallbackReturn:
        before = self._entities()
        self._configuring = True           # its parameters are declared now
        self.failure, self.faulted = '', False
        try:
            self.configure()
        except ValueError as err:          # a refused parameter, named
            self.failure = str(err)
        except Exception as err:           # noqa: B902 - a fault of the node: said, released
            self.failure, self.faulted = f'{type(err).__name__}: {err}', True
            self.get_logger().error(traceback.format_exc())
        finally:
            self._configuring = False
            self._made = self._new_entities(before)
        if self.failure:
            self.get_logger().error(f'configure failed: {self.failure}')
            self._release()
            return FAILURE
        self.configured = True
        return SUCCESS

    def on_activate(self, state: LifecycleState) -> TransitionCallbackReturn:
        self.activate()
        self.active = True
        self.get_logger().info('active')
        return SUCCESS

    def on_deactivate(self, state: LifecycleState) -> TransitionCallbackReturn:
        self.active = False
        self.deactivate()
        self.get_logger().info('inactive')
        return SUCCESS

    def on_cleanup(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._release()
        return SUCCESS

    def on_shutdown(self, state: LifecycleState) -> TransitionCallbackReturn:
        if self.active:
            self.active = False
            self.deactivate()
        self._release()
        return SUCCESS

    def on_error(self, state: LifecycleState) -> TransitionCallbackReturn:
        self.active = False
        self._release()
        return SUCCESS                    # back to unconfigured

    # -- what configure made -------------------------------------------------------------------
    def _entities(self) -> dict[str, list]:
        return {'publisher': list(self.publishers), 'subscription': list(self.subscriptions),
                'timer': list(self.timers), 'service': list(self.services),
                'client': list(self.clients)}

    def _new_entities(self, before: dict[str, list]) -> dict[str, list]:
        now = self._entities()
        return {kind: [e for e in now[kind] if all(e is not b for b in before[kind])]
                for kind in now}

    def _release(self) -> None:
        if self.transport is not None:
            self.transport.outbox.drop(self.get_fully_qualified_name())
            self.transport.forget(self)
        destroy: dict[str, Callable[[Any], Any]] = {
            'publisher': self.destroy_publisher, 'subscription': self.destroy_subscription,
            'timer': self.destroy_timer, 'service': self.destroy_service,
            'client': self.destroy_client}
        for kind, entities in self._made.items():
            for entity in entities:
                destroy[kind](entity)
        self._made = {}
        if self.configured:
            self.release()
        params = getattr(self, 'params', None)
        if params is not None:
            params.release()
            self.params = None
        self.configured = False

    def _refuse_unconfigured(self, parameters: list[Parameter]) -> SetParametersResult:
        if self.configured or self._configuring or \
                all(p.name == 'use_sim_time' for p in parameters):
            return SetParametersResult(successful=True)
        return SetParametersResult(successful=False, reason=f'{self.get_name()} is '
                                   f'{self.state_label()}: configure it to change parameters')

    # -- diagnostics ---------------------------------------------------------------------------
    def _lifecycle_report(self) -> Report:
        label = self.state_label()
        if self.active:
            level, message, values = self.report()
        elif self.configured:
            _, message, values = self.report()
            level, message = Level.OK, f'inactive (lifecycle): {message}'
        elif self.failure:
            level, message, values = Level.ERROR, f'configure failed: {self.failure}', {}
        else:
            level, message, values = Level.OK, 'unconfigured (lifecycle)', {}
        return level, message, {**values, 'lifecycle_state': label}
