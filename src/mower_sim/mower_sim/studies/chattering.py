"""``mower-sim chattering``: the voltage ripple of the realizable profile before and after the
smoothing of docs/chattering.md, in the windows where it was found, and the figure of it.

"Before" is today's realizable profile with the settings that removed the chattering put back
(``BEFORE``): the setpoint staircase into the second-order filter, ``sat`` at the edge of the
heading's boundary layer, the differentiator at the printed A = 100 and curvature steps at the
detour's junctions; and the two of docs/robustness.md (the yaw-rate limit of 4 rad/s, no
schedule of the position gains).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, NamedTuple

from mower_sim.offline.metrics import jitter
from mower_sim.config.files import load_config
from mower_sim.offline.scenarios import ScenarioResult, run_scenario

BEFORE = ('motors.setpoint_hold=zero', 'motors.setpoint_filter_order=2',
          'kinematic_controller.heading_switch=saturation',
          'kinematic_controller.differentiator_bandwidth=100',
          'trajectory_publisher.detour.transition_length=0',
          # and the two settings of docs/robustness.md, made after these
          'kinematic_controller.max_angular_speed=4',
          'kinematic_controller.position_gain_speed=0')

TURNS_01 = 'trajectory_publisher.detour.turn_speed=0.1'


class Case(NamedTuple):
    """One row: a realizable run and the window its ripple is measured over."""

    label: str
    scenario: str
    sets: tuple[str, ...]
    window: str            # 'start' (0.5-5 s), 'whole' (transient_ripple_V) or 'junctions'


CASES = (
    Case('circle', 'circle', (), 'start'),
    Case('circle, kinematic_rate=1000', 'circle', ('kinematic_rate=1000',), 'start'),
    Case('circle, setpoint_filter_bandwidth=30', 'circle',
         ('motors.setpoint_filter_bandwidth=30',), 'start'),
    Case('circle', 'circle', (), 'whole'),
    Case('detour (0.1 m/s turns)', 'detour', (TURNS_01,), 'start'),
    Case('detour (0.01 m/s turns)', 'detour', (), 'junctions'),
    Case('detour (0.1 m/s turns)', 'detour', (TURNS_01,), 'junctions'),
    Case('detour (0.01 m/s turns)', 'detour', (), 'whole'),
    Case('detour (0.1 m/s turns)', 'detour', (TURNS_01,), 'whole'),
)

WINDOWS = {'start': '0.5-5 s', 'whole': 'whole run from 0.2 s (transient_ripple_V)',
           'junctions': 'settled run, junctions included (voltage_ripple_V)'}


def simulate(case: Case, before: bool) -> ScenarioResult:
    sets = list(case.sets) + (list(BEFORE) if before else [])
    return run_scenario(case.scenario, 'realizable',
                        load_config(case.scenario, 'realizable', sets=sets))


def ripple(case: Case, result: ScenarioResult) -> dict[str, float | None]:
    """Left and right ripple [V] of ``result`` over the case's window."""
    s = result.summary
    if case.window == 'whole':
        return dict(s['transient_ripple_V'])
    if case.window == 'junctions':
        return dict(s['voltage_ripple_V'])
    run = result.tracking
    assert run is not None
    t = run.motor_col('t')
    return {side: jitter(t, run.motor_col(f'voltage_{side}'), 0.5, 5.0)
            for side in ('left', 'right')}


def measure() -> tuple[list[dict[str, Any]], dict[str, ScenarioResult]]:
    """Every case before and after; also the two circle runs, for the figure."""
    rows = []
    circles: dict[str, ScenarioResult] = {}
    cache: dict[tuple[tuple[str, ...], str, bool], ScenarioResult] = {}
    for case in CASES:
        row: dict[str, Any] = {'run': case.label, 'window': WINDOWS[case.window]}
        for before in (True, False):
            key = (case.sets, case.scenario, before)
            if key not in cache:
                cache[key] = simulate(case, before)
            result = cache[key]
            row['before' if before else 'after'] = ripple(case, result)
            settle = result.summary['settle_time_s']
            row[('before' if before else 'after') + '_settle_s'] = settle
            if case.scenario == 'circle' and not case.sets:
                circles['before' if before else 'after'] = result
        rows.append(row)
    return rows, circles


def table(rows: list[dict[str, Any]]) -> str:
    def pair(v: dict[str, float | None]) -> str:
        return ' / '.join('null' if x is None else f'{x:.3g}' for x in (v['left'], v['right']))
    lines = ['| run (realizable) | window | before: left / right [V] | after [V] |',
             '|---|---|---|---|']
    for r in rows:
        lines.append(f"| {r['run']} | {r['window']} | {pair(r['before'])} | {pair(r['after'])} |")
    return '\n'.join(lines)


def plot_circle_voltages(circles: dict[str, ScenarioResult], out: Path,
                         until: float = 6.0) -> None:
    """Both wheels' voltages on the circle's first seconds, before and after."""
    from mower_sim.reports.scenario_report import _plt
    plt = _plt()
    fig, axes = plt.subplots(2, 1, figsize=(11, 6.5), sharex=True)
    for ax, side in zip(axes, ('left', 'right')):
        for name, colour in (('before', 'tab:red'), ('after', 'tab:blue')):
            run = circles[name].tracking
            assert run is not None
            t = run.motor_col('t')
            keep = t <= until
            r = circles[name].summary['transient_ripple_V'][side]
            ax.plot(t[keep], run.motor_col(f'voltage_{side}')[keep], lw=0.6, color=colour,
                    label=f'{name} (transient_ripple_V {r:.2g} V)')
        ax.axhline(24.0, color='k', lw=0.6, ls=':')
        ax.axhline(-24.0, color='k', lw=0.6, ls=':')
        ax.set_ylabel(f'{side} voltage [V]')
        ax.legend(fontsize=8, loc='upper right')
        ax.grid(True, alpha=0.3)
    axes[0].set_title('circle (realizable): wheel voltages before and after the smoothing '
                      '(docs/chattering.md)')
    axes[-1].set_xlabel('t [s]')
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def chattering_summary(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """JSON-ready rows."""
    from mower_sim.reports.scenario_report import to_jsonable
    return {'before_sets': list(BEFORE), 'rows': to_jsonable(rows)}
