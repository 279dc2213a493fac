"""Input checks of the controllers (no rclpy): what may reach a control law, and what not.

A controller node asks ``FeedbackGuard.check`` before it steps its law; a refused sample is
counted by reason and the node keeps its last safe output. Time is integer nanoseconds (the
message stamps).
"""

from __future__ import annotations

import math
from collections import Counter

# Reasons a sample is refused (the keys of ``FeedbackGuard.refused``).
NON_FINITE = 'non_finite'
IMPLAUSIBLE = 'implausible'
STAMP_BACKWARDS = 'stamp_backwards'
DT_TOO_LONG = 'dt_too_long'
# A law's own output that is not finite: never published (both controllers count it here).
NON_FINITE_OUTPUT = 'non_finite_output'


class FeedbackGuard:
    """Accept or refuse timed samples of a measured value.

    Parameters
    ----------
    max_abs : float
        Largest physically possible magnitude; 0 = no bound.
    max_dt_ns : int
        Longest gap between accepted samples [ns]; a longer gap is refused and the caller
        should restart its law (its observer state is that old); 0 = no bound.
    """

    def __init__(self, max_abs: float, max_dt_ns: int) -> None:
        self.max_abs = max_abs
        self.max_dt_ns = max_dt_ns
        self.last_ns: int | None = None
        self.refused: Counter = Counter()

    def check(self, stamp_ns: int, *values: float) -> str | None:
        """``None`` if the sample may be used, else the reason it is refused."""
        reason = None
        if not all(math.isfinite(v) for v in values):
            reason = NON_FINITE
        elif self.max_abs > 0.0 and any(abs(v) > self.max_abs for v in values):
            reason = IMPLAUSIBLE
        elif self.last_ns is not None and stamp_ns <= self.last_ns:
            reason = STAMP_BACKWARDS
        elif self.last_ns is not None and self.max_dt_ns > 0 and \
                stamp_ns - self.last_ns > self.max_dt_ns:
            reason = DT_TOO_LONG
            self.last_ns = None          # the next sample starts afresh
        if reason is None:
            self.last_ns = stamp_ns
        else:
            self.refused[reason] += 1
        return reason

    def restart(self) -> None:
        """Forget the last stamp (after a timeout: the next sample starts afresh)."""
        self.last_ns = None

    @property
    def refused_total(self) -> int:
        return sum(self.refused.values())


def is_stale(age_ns: int | None, timeout_s: float) -> bool:
    """True if an input ``age_ns`` old (None = never received) exceeds ``timeout_s``.

    A timeout of 0 disables the check (as diff_drive_controller users asked for).
    """
    if timeout_s <= 0.0:
        return False
    return age_ns is None or age_ns > timeout_s * 1e9
