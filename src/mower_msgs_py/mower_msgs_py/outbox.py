"""Observer samples off the control path: a bounded, non-blocking outbox (no rclpy).

What a node publishes for observers (``controller_state``, ``tracking_error``, ``cmd_vel``: a
plotter, a recorder, the launcher's monitor) must never delay, block or crash the computation
of a voltage or a setpoint. This is the pattern of ros2_control's
``realtime_tools::RealtimePublisher``, for a single-threaded Python node:

- the control callback calls ``offer(publish, build, *args)``: it stores the values (a tuple
  of floats and a message builder) and returns at once; it never builds the message, never
  calls DDS and never waits;
- the node's spin loop calls ``flush`` between executor events, so an input that is waiting
  (the next encoder sample) is always served before an observer message is built and sent;
- the outbox holds at most ``capacity`` samples: when the loop has no time left for observers
  the oldest sample is dropped and counted; a publish that raises (a DDS writer that refuses)
  is counted too and never reaches the control callback.

``dropped`` and ``failed`` are reported in each node's ``/diagnostics``, counted per owner (the
node that offered the sample): nodes composed into one process share one outbox, and each
reports its own samples.
"""

from __future__ import annotations

from collections import Counter, deque
from typing import Any, Callable

# Samples held at most: 0.1 s of two 1 kHz observer streams (a motor controller's state and a
# re-sent answer), far more than one spin-loop iteration produces.
CAPACITY = 256
# Samples built and published per spin-loop iteration, between which inputs are served
# first: more than one control step produces (a motor controller queues one state message).
BATCH = 4


class Outbox:
    """Observer messages waiting to be built and published, oldest first."""

    def __init__(self, capacity: int = CAPACITY) -> None:
        if capacity < 1:
            raise ValueError(f'outbox capacity = {capacity}: must be at least 1')
        self.capacity = capacity
        self._queue: deque = deque()
        self.offered = 0          # samples handed over by the control path
        self.sent = 0             # published
        self.last_error = ''      # what the last failure said
        # Per owner: overwritten before the loop had time for them; building or publishing
        # raised.
        self.dropped_by: Counter[str] = Counter()
        self.failed_by: Counter[str] = Counter()

    @property
    def dropped(self) -> int:
        return sum(self.dropped_by.values())

    @property
    def failed(self) -> int:
        return sum(self.failed_by.values())

    def __len__(self) -> int:
        return len(self._queue)

    def drop(self, owner: str) -> int:
        """Forget ``owner``'s queued messages (its publishers are about to be destroyed: a
        managed node's cleanup); return how many, which are not counted as dropped."""
        kept = deque(entry for entry in self._queue if entry[3] != owner)
        gone = len(self._queue) - len(kept)
        self._queue = kept
        return gone

    def offer(self, publish: Callable[[Any], None], build: Callable[..., Any],
              *args: Any, owner: str = '') -> None:
        """Hand over one sample: ``publish(build(*args))`` happens later, in ``flush``;
        ``owner`` names the node it is counted for."""
        self.offered += 1
        if len(self._queue) >= self.capacity:
            self.dropped_by[self._queue.popleft()[3]] += 1
        self._queue.append((publish, build, args, owner))

    def flush(self, limit: int = 1 << 30) -> int:
        """Build and publish up to ``limit`` waiting samples; return how many were taken."""
        queue = self._queue
        done = 0
        while queue and done < limit:
            publish, build, args, owner = queue.popleft()
            done += 1
            try:
                publish(build(*args))
                self.sent += 1
            except Exception as err:     # noqa: B902 - an observer never stops the loop
                self.failed_by[owner] += 1
                self.last_error = f'{type(err).__name__}: {err}'
        return done

    def counts(self, owner: str | None = None) -> dict[str, int]:
        """Diagnostics values: what was dropped or failed since the start, of ``owner``'s
        samples (None: of all)."""
        if owner is None:
            return {'observer_samples_dropped': self.dropped,
                    'observer_publish_failures': self.failed}
        return {'observer_samples_dropped': self.dropped_by[owner],
                'observer_publish_failures': self.failed_by[owner]}
