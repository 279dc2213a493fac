"""The lockstep barrier of the simulated plant (no rclpy; stamps are integer nanoseconds).

In lockstep the plant publishes the encoder sample of step k, then waits. It takes the step
(applies the voltages over [t_k, t_k+1) and publishes step k + 1) only when

- both motor controllers answered step k (a voltage stamped t_k from each), and
- every observer that is part of the barrier (the launcher's monitor, which also records the
  bag) holds everything up to at most ``window`` steps before step k + 1.

The observers report the newest stamp up to which they hold every sample (topic
``observed``). Until an observer has reported at all, only step 0 is published: the plant
re-sends step 0 (and the controllers answer it again) until the observer has it, so an
observer whose subscriptions matched late still holds the run from step 0. Afterwards the
window lets the observer run behind the graph without slowing it, and the observer topics'
writers keep more samples (``topics.OBSERVER``, depth 100) than the window lets pile up, so a
reliable observer never loses one.
"""

from __future__ import annotations

WHEELS = ('left', 'right')
OBSERVER_WINDOW = 50     # motor steps an observer may be behind (depth 100 > 50 + 10 + resent)


class LockstepBarrier:
    """Which voltages answer step k, and whether the observers let step k + 1 be published."""

    def __init__(self, period_ns: int, observers: int = 0,
                 window: int = OBSERVER_WINDOW) -> None:
        if period_ns <= 0 or observers < 0 or window < 1:
            raise ValueError(f'lockstep barrier: period_ns = {period_ns}, observers = '
                             f'{observers}, window = {window}: need period_ns > 0, '
                             'observers >= 0, window >= 1')
        self.period_ns = period_ns
        self.observers = observers
        self.window = window
        self._voltages: dict[str, dict[int, float]] = {w: {} for w in WHEELS}
        self.acks: dict[str, int] = {}          # observer -> newest stamp it holds all of

    def add_voltage(self, wheel: str, stamp: int, volts: float, k: int) -> bool:
        """A voltage answering step ``stamp``; False if it answers a step already taken
        (an answer to a re-sent step, or a safe 0 V sent on the controller's own)."""
        if stamp < k * self.period_ns:
            return False
        self._voltages[wheel][stamp] = volts
        return True

    def add_ack(self, observer: str, stamp: int) -> None:
        """``observer`` holds every sample up to ``stamp`` (acks never go back)."""
        self.acks[observer] = max(stamp, self.acks.get(observer, stamp))

    def observers_allow(self, k: int) -> bool:
        """True if step ``k`` may be published as far as the observers are concerned."""
        if self.observers == 0 or k == 0:
            return True
        if len(self.acks) < self.observers:
            return False                 # nobody holds step 0 yet: re-send it, do not go on
        return k * self.period_ns - min(self.acks.values()) <= self.window * self.period_ns

    def answered(self, k: int) -> bool:
        """Both voltages answering step ``k`` are in."""
        t = k * self.period_ns
        return all(t in v for v in self._voltages.values())

    def take(self, k: int) -> tuple[float, float]:
        """The voltages (left, right) answering step ``k``, removed from the barrier."""
        t = k * self.period_ns
        return self._voltages['left'].pop(t), self._voltages['right'].pop(t)
