"""``mower-launch --live [PORT]``: the run served to Foxglove as it goes (the Foxglove SDK's
WebSocket server, protocol ``foxglove.sdk.v1``).

An observer like the monitor, and in the monitor's process (the launcher's): the control path
never waits for it. The monitor's callbacks hand each sample to ``LiveView`` in O(1) (the
newest sample of each stream is kept, the one before it counted as superseded if it was not
sent yet; the tracked path's points go into a bounded queue, counted when it is full); a
thread of its own sends the newest of each stream ``SEND_HZ`` times a wall second, and the
tracked path, the diagnostics and the view's own counts once every ``SLOW_EVERY_S``. The SDK
keeps at most ``BACKLOG`` messages for each client and drops the oldest when a client does not
read, so a client that never reads costs the run nothing but the encoding of what is sent.

Channels (the layout ``config/foxglove/mower_live.json`` opens them; ``layout()`` writes it):

======================  =========================  ===========================================
``/tf``                 foxglove.FrameTransform    ``odom`` -> ``base_link``: the pose tracked
``/reference``          foxglove.PoseInFrame       the reference point, the desired heading
``/true_pose``          foxglove.PoseInFrame       the true pose (simulated plant, emulator)
``/scene``              foxglove.SceneUpdate       lawn, keep-out zones, plan, tracked path,
                                                   the robot's body (on ``base_link``)
``/tracking``           JSON                       tracking errors, speeds, limit scale
``/wheels/left``,       JSON                       setpoint, speed, voltage, ... of the wheel's
``/wheels/right``                                  speed controller (``topics.MOTOR_CHANNELS``)
``/diagnostics``        JSON                       the newest status of every node
``/log``                foxglove.Log               a node's status when its level or message
                                                   changes
``/live_view``          JSON                       what the view sent, superseded and dropped
======================  =========================  ===========================================

Every message is logged at the sample's stamp (the run's time), so Foxglove's plots have the
run's time on their x axis.
"""

from __future__ import annotations

import collections
import math
import threading
from typing import Any, Sequence

import numpy as np
from foxglove import ServerListener

from mower_msgs_py import topics

DEFAULT_PORT = 8765
DEFAULT_HOST = '127.0.0.1'        # localhost only unless asked (--live-host)
SEND_HZ = 20.0                    # newest pose, errors and wheel states per wall second
SLOW_EVERY_S = 1.0                # the tracked path, diagnostics and counts [s of wall time]
BACKLOG = 256                     # messages kept for a client that does not read (SDK)
PATH_POINTS = 5000                # the tracked path drawn: at most this many points
PATH_SPACING_M = 0.05             # ... at least this far apart (doubled when full)
PENDING_POINTS = 20000            # path points waiting for the sender thread, at most
BODY_LENGTH_M = 0.6               # the robot's body as drawn (the track width sets its width)
LAYOUT_FILE = 'config/foxglove/mower_live.json'

TRACKING_FIELDS = ('x_error', 'y_error', 'heading_error', 'desired_heading', 'linear_speed',
                   'angular_speed', 'limit_scale')
WHEEL_FIELDS = ('setpoint', 'filtered_setpoint', 'speed', 'speed_error', 'voltage',
                'command_voltage', 'disturbance_estimate')
_T = {name: k for k, name in enumerate(topics.TRACKING_CHANNELS)}
_M = {name: k for k, name in enumerate(topics.MOTOR_CHANNELS)}
CHANNELS = ('/tf', '/reference', '/true_pose', '/scene', '/tracking', '/wheels/left',
            '/wheels/right', '/diagnostics', '/log', '/live_view')

# Colours of the scene (r, g, b, a).
LAWN_RGBA = (0.1, 0.5, 0.1, 1.0)
ZONE_RGBA = (0.8, 0.2, 0.1, 1.0)
PLAN_RGBA = (0.2, 0.4, 0.8, 0.8)
TRACK_RGBA = (0.9, 0.6, 0.0, 1.0)
BODY_RGBA = (0.3, 0.3, 0.3, 0.8)


def _object_schema(fields: Sequence[str]) -> dict:
    return {'type': 'object', 'properties': {f: {'type': 'number'} for f in fields}
            | {'t': {'type': 'number', 'description': 'the sample stamp [s]'}}}


class Newest:
    """The newest value of each key; a value put over one not yet taken is counted."""

    def __init__(self) -> None:
        self._items: dict[Any, Any] = {}
        self._lock = threading.Lock()
        self.offered = 0
        self.superseded = 0

    def put(self, key: Any, value: Any) -> None:
        with self._lock:
            self.offered += 1
            if key in self._items:
                self.superseded += 1
            self._items[key] = value

    def take(self) -> dict[Any, Any]:
        with self._lock:
            items, self._items = self._items, {}
        return items


def tracking_record(stamp: int, values: Sequence[float]) -> dict[str, float]:
    """The ``/tracking`` message of a ``tracking_error`` sample (``topics.TRACKING_CHANNELS``):
    the named channels, the position error [m] and the stamp ``t`` [s]."""
    out = {name: float(values[_T[name]]) for name in TRACKING_FIELDS}
    out['position_error'] = math.hypot(out['x_error'], out['y_error'])
    out['t'] = stamp * 1e-9
    return out


def wheel_record(stamp: int, values: Sequence[float]) -> dict[str, float]:
    """The ``/wheels/<wheel>`` message of a controller state (``topics.MOTOR_CHANNELS``)."""
    out = {name: float(values[_M[name]]) for name in WHEEL_FIELDS}
    out['t'] = stamp * 1e-9
    return out


def pose_of_tracking(values: Sequence[float]) -> tuple[tuple[float, float, float],
                                                       tuple[float, float, float]]:
    """``((x, y, theta) tracked, (x_ref, y_ref, theta_d))`` from a tracking sample: the pose
    is ``x``, ``y`` and ``theta_d + heading_error`` (the error is theta - theta_d), the
    reference point is the pose less the errors."""
    x, y = float(values[_T['x']]), float(values[_T['y']])
    theta_d = float(values[_T['desired_heading']])
    theta = theta_d + float(values[_T['heading_error']])
    return (x, y, theta), (x - float(values[_T['x_error']]),
                           y - float(values[_T['y_error']]), theta_d)


class LiveView:
    """The Foxglove server of one run (see the module's docstring). ``port`` 0 picks a free
    one (``self.port``)."""

    def __init__(self, port: int = DEFAULT_PORT, host: str = DEFAULT_HOST,
                 track_width: float = 0.5, name: str = 'mower-launch') -> None:
        import foxglove
        from foxglove import channels as fc
        from mower_sim.offline.stream_figure import BoundedPath
        self.track_width = track_width
        self.context = foxglove.Context()
        self.newest = Newest()
        self.statuses: dict[str, tuple[int, str]] = {}   # sender thread's own
        self.logged: dict[str, tuple[int, str]] = {}
        self.pending: collections.deque[tuple[float, float]] = collections.deque()
        self.path = BoundedPath(PATH_SPACING_M, PATH_POINTS)
        self.path_dropped = 0
        self.sent = 0
        self.clients: set[int] = set()       # ids of the clients that subscribed
        self.subscriptions = 0
        self.strips: list[tuple[str, Sequence[tuple[float, float]],
                                tuple[float, float, float, float], float]] = []
        self.plan: Sequence[tuple[float, float]] = ()
        self._scene_due = threading.Event()
        self._stamp = 0
        self._stop = threading.Event()
        ctx = self.context
        self.ch: dict[str, Any] = {
            '/tf': fc.FrameTransformChannel('/tf', context=ctx),
            '/reference': fc.PoseInFrameChannel('/reference', context=ctx),
            '/true_pose': fc.PoseInFrameChannel('/true_pose', context=ctx),
            '/scene': fc.SceneUpdateChannel('/scene', context=ctx),
            '/log': fc.LogChannel('/log', context=ctx),
            '/tracking': foxglove.Channel(
                '/tracking', schema=_object_schema(TRACKING_FIELDS + ('position_error',)),
                context=ctx),
            '/diagnostics': foxglove.Channel('/diagnostics', context=ctx),
            '/live_view': foxglove.Channel('/live_view', context=ctx),
        }
        for wheel in topics.WHEELS:
            self.ch[f'/wheels/{wheel}'] = foxglove.Channel(
                f'/wheels/{wheel}', schema=_object_schema(WHEEL_FIELDS), context=ctx)
        self.server = foxglove.start_server(
            name=name, host=host, port=port, context=ctx, server_listener=_Listener(self),
            message_backlog_size=BACKLOG)
        self.port = self.server.port
        self.thread = threading.Thread(target=self._run, name='live-view', daemon=True)
        self.thread.start()

    # -- from the monitor's callbacks (O(1), never waits on a client) -----------------------
    def tracking(self, stamp: int, values: Sequence[float]) -> None:
        self.newest.put('tracking', (stamp, values))
        if len(self.pending) < PENDING_POINTS:
            self.pending.append((float(values[_T['x']]), float(values[_T['y']])))
        else:
            self.path_dropped += 1

    def motor(self, wheel: str, stamp: int, values: Sequence[float]) -> None:
        self.newest.put(wheel, (stamp, values))

    def truth(self, stamp: int, x: float, y: float, yaw: float) -> None:
        self.newest.put('truth', (stamp, x, y, yaw))

    def status(self, name: str, level: int, message: str) -> None:
        self.newest.put(('status', name), (level, message))

    def set_plan(self, points: Sequence[tuple[float, float]]) -> None:
        """The mowing path (``mow_path``), drawn when there are no lawn markers."""
        self.newest.put('plan', list(points))

    def set_strips(self, strips: Sequence[tuple[str, Sequence[tuple[float, float]],
                                                tuple[float, float, float, float], float]]
                   ) -> None:
        """The lawn's line strips (``lawn_markers``): ``(name, points, rgba, width)``."""
        self.newest.put('strips', list(strips))

    # -- the sender thread ------------------------------------------------------------------
    def _run(self) -> None:
        period = 1.0 / SEND_HZ
        rounds_per_slow = max(1, int(round(SLOW_EVERY_S * SEND_HZ)))
        k = 0
        while not self._stop.wait(period):
            self.send(slow=k % rounds_per_slow == 0)
            k += 1
        self.send(slow=True)

    def send(self, slow: bool = False) -> None:
        """One round: the newest of each stream, and with ``slow`` the path, diagnostics and
        counts. Called by the sender thread only."""
        items = self.newest.take()
        for key, value in items.items():
            if isinstance(key, tuple):
                self.statuses[key[1]] = value
            elif key == 'tracking':
                self._send_tracking(*value)
            elif key in topics.WHEELS:
                stamp, values = value
                self._log(f'/wheels/{key}', wheel_record(stamp, values), stamp)
            elif key == 'truth':
                stamp, x, y, yaw = value
                self._log('/true_pose', self._pose_in_frame(stamp, x, y, yaw), stamp)
            elif key == 'strips':
                self.strips = value
                self._scene_due.set()
            elif key == 'plan':
                self.plan = value
                self._scene_due.set()
        if self._scene_due.is_set():
            self._scene_due.clear()
            self._send_scene()
        if slow:
            self._send_slow()

    def _log(self, channel: str, message: Any, stamp: int) -> None:
        ch = self.ch[channel]
        if ch.has_sinks():                # a client subscribed to it
            ch.log(message, log_time=max(0, int(stamp)))
            self.sent += 1

    def _send_tracking(self, stamp: int, values: Sequence[float]) -> None:
        from foxglove.messages import FrameTransform
        self._stamp = stamp
        (x, y, theta), (xr, yr, theta_d) = pose_of_tracking(values)
        self._log('/tracking', tracking_record(stamp, values), stamp)
        self._log('/tf', FrameTransform(
            timestamp=_timestamp(stamp), parent_frame_id=topics.ODOM_FRAME,
            child_frame_id=topics.BASE_FRAME, translation=_vector(x, y),
            rotation=_yaw(theta)), stamp)
        self._log('/reference', self._pose_in_frame(stamp, xr, yr, theta_d), stamp)

    @staticmethod
    def _pose_in_frame(stamp: int, x: float, y: float, yaw: float) -> Any:
        from foxglove.messages import Pose, PoseInFrame
        return PoseInFrame(timestamp=_timestamp(stamp), frame_id=topics.ODOM_FRAME,
                           pose=Pose(position=_vector(x, y), orientation=_yaw(yaw)))

    def _send_scene(self) -> None:
        """The lawn, zones and plan, and the robot's body: sent when they arrive and again
        to each client that subscribes to ``/scene``."""
        from foxglove.messages import CubePrimitive, Pose, SceneEntity, SceneUpdate, Vector3
        entities = []
        strips = self.strips or ([('plan', self.plan, PLAN_RGBA, 0.02)] if self.plan else [])
        for k, (name, points, rgba, width) in enumerate(strips):
            entities.append(SceneEntity(
                timestamp=_timestamp(self._stamp), frame_id=topics.ODOM_FRAME,
                id=f'{name}/{k}', lines=[_line(points, rgba, width)]))
        entities.append(SceneEntity(
            timestamp=_timestamp(self._stamp), frame_id=topics.BASE_FRAME, id='robot',
            frame_locked=True, cubes=[CubePrimitive(
                pose=Pose(position=_vector(0.0, 0.0, 0.1), orientation=_yaw(0.0)),
                size=Vector3(x=BODY_LENGTH_M, y=self.track_width, z=0.2),
                color=_colour(BODY_RGBA))]))
        self._log('/scene', SceneUpdate(entities=entities), self._stamp)

    def _send_slow(self) -> None:
        from foxglove.messages import Log, LogLevel, SceneEntity, SceneUpdate
        drained = len(self.pending)
        if drained:
            xy = [self.pending.popleft() for _ in range(drained)]
            points = np.array(xy)
            self.path.update(points[:, 0], points[:, 1])
        if self.path.count:               # every round: a client that joins late gets it too
            self._log('/scene', SceneUpdate(entities=[SceneEntity(
                timestamp=_timestamp(self._stamp), frame_id=topics.ODOM_FRAME,
                id='tracked_path', lines=[_line(self.path.points(), TRACK_RGBA, 0.03)])]),
                self._stamp)
        if self.statuses:
            self._log('/diagnostics', {'t': self._stamp * 1e-9, 'status': [
                {'name': n, 'level': lv, 'message': m}
                for n, (lv, m) in sorted(self.statuses.items())]}, self._stamp)
            levels = {0: LogLevel.Info, 1: LogLevel.Warning, 2: LogLevel.Error}
            for name, (level, message) in sorted(self.statuses.items()):
                if self.logged.get(name) != (level, message):
                    self.logged[name] = (level, message)
                    self._log('/log', Log(timestamp=_timestamp(self._stamp),
                                          level=levels.get(level, LogLevel.Unknown),
                                          message=message, name=name), self._stamp)
        self._log('/live_view', self.counts(), self._stamp)

    def counts(self) -> dict[str, int]:
        """What the view was offered, sent and could not send (the run's ``graph.live``)."""
        return {'port': self.port, 'samples_offered': self.newest.offered,
                'samples_superseded': self.newest.superseded, 'messages_sent': self.sent,
                'path_points_dropped': self.path_dropped, 'clients': len(self.clients),
                'subscriptions': self.subscriptions}

    def close(self) -> dict[str, int]:
        """Send what is left, stop the server; the counts."""
        self._stop.set()
        self.thread.join(10.0)
        self.server.stop()
        return self.counts()


class _Listener(ServerListener):
    """The SDK's server callbacks (on its own thread): count the subscriptions and their
    clients, resend the scene to a client that subscribes to it."""

    def __init__(self, view: LiveView) -> None:
        self.view = view

    def on_subscribe(self, client: Any, channel: Any) -> None:
        self.view.subscriptions += 1
        self.view.clients.add(client.id)
        if channel.topic == '/scene':
            self.view._scene_due.set()


# -- foxglove message parts ------------------------------------------------------------------
def _timestamp(stamp: int) -> Any:
    from foxglove.messages import Timestamp
    stamp = max(0, int(stamp))
    return Timestamp(sec=stamp // 1_000_000_000, nsec=stamp % 1_000_000_000)


def _vector(x: float, y: float, z: float = 0.0) -> Any:
    from foxglove.messages import Vector3
    return Vector3(x=float(x), y=float(y), z=float(z))


def _yaw(theta: float) -> Any:
    from foxglove.messages import Quaternion
    return Quaternion(x=0.0, y=0.0, z=math.sin(0.5 * theta), w=math.cos(0.5 * theta))


def _colour(rgba: Sequence[float]) -> Any:
    from foxglove.messages import Color
    r, g, b, a = (float(v) for v in rgba)
    return Color(r=r, g=g, b=b, a=a)


def _line(points: Any, rgba: Sequence[float], width: float) -> Any:
    from foxglove.messages import LinePrimitive, LinePrimitiveLineType, Point3
    return LinePrimitive(type=LinePrimitiveLineType.LineStrip, thickness=float(width),
                         points=[Point3(x=float(x), y=float(y), z=0.0) for x, y in points],
                         color=_colour(rgba))


# -- the layout to open in Foxglove ------------------------------------------------------------
def layout() -> Any:
    """The Foxglove layout of the live view (``LAYOUT_FILE`` holds ``layout().to_json()``):
    the 3D scene following the robot, plots of the tracking errors, of each wheel's speed
    against its setpoints and of the voltages, and the diagnostics."""
    import foxglove.layouts as fl

    def plot(title: str, series: Sequence[tuple[str, str]]) -> Any:
        return fl.PlotPanel(title=title, config=fl.PlotConfig(
            paths=[fl.PlotSeries(value=path, label=label) for path, label in series]))
    scene = fl.ThreeDeePanel(title='lawn', config=fl.ThreeDeeConfig(
        follow_tf=topics.BASE_FRAME, fixed_frame=topics.ODOM_FRAME,
        follow_mode='follow-position',
        topics={'/scene': fl.BaseRendererSceneUpdateTopicSettings(visible=True),
                '/reference': fl.BaseRendererPoseTopicSettings(visible=True, type='arrow',
                                                               color='#e0a000'),
                '/true_pose': fl.BaseRendererPoseTopicSettings(visible=True, type='arrow',
                                                               color='#20a020')}))
    errors = plot('tracking errors [m, rad]', [
        ('/tracking.position_error', 'position error [m]'),
        ('/tracking.heading_error', 'heading error [rad]')])
    speeds = plot('wheel speeds [rad/s]', [
        (f'/wheels/{w}.{f}', f'{w} {f}') for w in topics.WHEELS
        for f in ('filtered_setpoint', 'speed')])
    volts = plot('voltages [V]', [(f'/wheels/{w}.voltage', f'{w} voltage')
                                  for w in topics.WHEELS])
    diagnostics = fl.RawMessagesPanel(title='diagnostics', config=fl.RawMessagesConfig(
        topic_path='/diagnostics.status', expansion='all'))
    log = fl.LogPanel(title='status changes', config=fl.LogConfig(topic_to_render='/log'))
    return fl.Layout(content=fl.SplitContainer(direction='row', items=[
        fl.SplitItem(proportion=3, content=scene),
        fl.SplitItem(proportion=2, content=fl.SplitContainer(direction='column', items=[
            fl.SplitItem(content=errors), fl.SplitItem(content=speeds),
            fl.SplitItem(content=volts), fl.SplitItem(content=diagnostics),
            fl.SplitItem(content=log)]))]))
