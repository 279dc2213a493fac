"""Whether a realtime run keeps up with the wall clock (no rclpy; times in integer ns).

The realtime plant publishes one encoder sample per motor period of wall time and applies the
newest voltages. On a machine too slow or too busy for the graph, two things go wrong, and
``RealtimeLedger`` counts both in bounded memory however long the mission:

- **sim-time slip**: the plant fell more than 10 periods behind the wall clock and let
  simulated time slip rather than integrate a burst (``slip_ns``);
- **unanswered samples**: an encoder sample that did not get a voltage from both wheels
  within ``DUE_AFTER`` samples (``published`` against ``answered``); an answer later than one
  period is counted as ``late``.

The run keeps up while at least ``min_answered`` of the samples are answered by both wheels,
over the whole run so far: that is the controllers' part. Sim-time slip is the simulator's own:
its pacing thread woke late (a busy machine descheduled it), and rather than integrate a burst
it let simulated time pause, so the controllers saw no jump and every figure of the run is on
the stamps. Beyond ``max_slip`` of the wall time it is stated (``slip_note``), with what it
means, and does not fail the run. Latencies (encoder
sample published -> both voltages in) go into a log-spaced histogram, not a list.
"""

from __future__ import annotations

import math

WHEELS = ('left', 'right')
NOT_KEEPING_UP = 'not keeping up: '      # how the plant's ERROR status begins
ANSWER_HORIZON = 1000     # samples after which an unanswered one is forgotten
DUE_AFTER = 100           # samples after which an unanswered one counts against the run
JUDGED_AFTER_NS = 1_000_000_000   # no verdict on the slip before 1 s of wall time
_BINS_PER_DECADE = 40     # latency histogram resolution: 6 % per bin
_DECADES = 7              # 1 us ... 10 s


class LatencyHistogram:
    """Counts of latencies [ns] in log-spaced bins; percentiles to one bin (6 %)."""

    def __init__(self) -> None:
        self.counts = [0] * (_BINS_PER_DECADE * _DECADES + 1)
        self.count = 0
        self.max_ns = 0

    def add(self, ns: int) -> None:
        us = max(ns, 1) * 1e-3
        i = int(math.log10(max(us, 1.0)) * _BINS_PER_DECADE)
        self.counts[min(i, len(self.counts) - 1)] += 1
        self.count += 1
        self.max_ns = max(self.max_ns, ns)

    def percentile_us(self, q: float) -> float:
        """The upper edge [us] of the bin holding the ``q``-th percentile (NaN if empty)."""
        if not self.count:
            return math.nan
        rank = q / 100.0 * self.count
        seen = 0
        for i, c in enumerate(self.counts):
            seen += c
            if seen >= rank and c:
                return min(10 ** ((i + 1) / _BINS_PER_DECADE), self.max_ns * 1e-3)
        return self.max_ns * 1e-3


class RealtimeLedger:
    """Samples published and answered, latency and slip of a realtime plant."""

    def __init__(self, period_ns: int, max_slip: float = 0.05,
                 min_answered: float = 0.95) -> None:
        self.period_ns = period_ns
        self.max_slip = max_slip
        self.min_answered = min_answered
        self._pending: dict[int, tuple[int, set]] = {}   # stamp -> (wall ns sent, wheels in)
        self.published = 0
        self.answered = 0          # both wheels answered
        self.late = 0              # ... but more than one period after the sample went out
        self.unanswered = 0        # not answered by both within ANSWER_HORIZON samples
        self.slip_ns = 0
        self.start_wall_ns: int | None = None
        self.latency = LatencyHistogram()

    def sent(self, stamp: int, wall_ns: int) -> None:
        if self.start_wall_ns is None:
            self.start_wall_ns = wall_ns
        self.published += 1
        self._pending[stamp] = (wall_ns, set())
        while len(self._pending) > ANSWER_HORIZON:
            del self._pending[next(iter(self._pending))]    # the oldest (dicts keep order)
            self.unanswered += 1

    def voltage(self, wheel: str, stamp: int, wall_ns: int) -> None:
        entry = self._pending.get(stamp)
        if entry is None:
            return                       # a sample already counted, or not ours
        entry[1].add(wheel)
        if len(entry[1]) == len(WHEELS):
            latency = wall_ns - entry[0]
            self.latency.add(latency)
            self.answered += 1
            self.late += latency > self.period_ns
            del self._pending[stamp]

    def slipped(self, ns: int) -> None:
        self.slip_ns += ns

    def answered_fraction(self) -> float:
        """Answered samples among those old enough to have been answered (sent more than
        ``DUE_AFTER`` samples ago)."""
        overdue = 0
        if len(self._pending) > DUE_AFTER:
            newest = next(reversed(self._pending))
            limit = newest - DUE_AFTER * self.period_ns
            overdue = sum(1 for stamp in self._pending if stamp < limit)
        due = self.answered + self.unanswered + overdue
        return self.answered / due if due else 1.0

    def slip_fraction(self, wall_ns: int) -> float:
        """Sim-time slip over the wall time since the first sample (0 before 1 s of it)."""
        if self.start_wall_ns is None or wall_ns - self.start_wall_ns < JUDGED_AFTER_NS:
            return 0.0
        return self.slip_ns / (wall_ns - self.start_wall_ns)

    def keeping_up(self, wall_ns: int) -> bool:
        return self.answered_fraction() >= self.min_answered

    def problem(self, wall_ns: int) -> str | None:
        """Why the run does not keep up, or None."""
        answered = self.answered_fraction()
        if answered < self.min_answered:
            return (f'only {answered:.1%} of the encoder samples answered by both wheels (at '
                    f'least {self.min_answered:.0%})')
        return None

    def slip_note(self, wall_ns: int) -> str | None:
        """What a slip beyond ``max_slip`` means, or None (no figure in it: the figures are
        ``values``' ``sim_time_slip_s`` and ``slip_fraction``, one of each)."""
        if self.slip_fraction(wall_ns) <= self.max_slip:
            return None
        return ('sim time slipped: the simulator\'s pacing thread woke more than 10 periods '
                'late (a busy machine) and paused simulated time rather than jump it; the '
                'controllers saw no gap, and the tracking figures, taken on the stamps, stand')

    def values(self, wall_ns: int) -> dict[str, float | int]:
        wall = 0 if self.start_wall_ns is None else wall_ns - self.start_wall_ns
        return {'wall_time_s': wall * 1e-9,
                'samples_published': self.published, 'samples_answered': self.answered,
                'samples_answered_late': self.late, 'samples_unanswered': self.unanswered,
                'answered_fraction': self.answered_fraction(),
                'sim_time_slip_s': self.slip_ns * 1e-9,
                'slip_fraction': self.slip_fraction(wall_ns),
                'latency_p50_us': self.latency.percentile_us(50),
                'latency_p99_us': self.latency.percentile_us(99),
                'latency_max_us': self.latency.max_ns * 1e-3}

    def summary(self) -> str:
        """One log line (``mower-sim bench-graph`` reads it)."""
        h = self.latency
        if not h.count:
            return 'latency: no samples'
        return (f'encoder-to-voltage latency: median {h.percentile_us(50):.0f} us, p99 '
                f'{h.percentile_us(99):.0f} us, max {h.max_ns * 1e-3:.0f} us over {h.count} '
                f'samples; {self.published} published, {self.answered} answered '
                f'({self.late} late), sim time slipped {self.slip_ns * 1e-9:.3f} s')
