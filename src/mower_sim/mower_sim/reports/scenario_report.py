"""Tables and figures of scenario results (matplotlib, Agg backend)."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from mower_sim.reports.paper_values import PAPER_NUMBERS
from mower_sim.offline.bands import SETTLED_BAND
from mower_sim.offline.scenarios import ScenarioResult
from mower_sim.offline.columns import SINGLE_COLUMNS
from mower_sim.offline.simulator import TrackingRun


def lookup(summary: dict[str, Any], dotted: str) -> Any:
    """Value at a dotted key path of a summary (``None`` if absent)."""
    node: Any = summary
    for part in dotted.split('.'):
        if not isinstance(node, dict) or part not in node:
            return None
        node = node[part]
    return node


def fmt(value: Any) -> str:
    """Numbers with 4 significant digits; ``None`` as ``null`` (never settles / n/a)."""
    if value is None:
        return 'null'
    if isinstance(value, bool):
        return 'yes' if value else 'no'
    if isinstance(value, float):
        if math.isinf(value):
            return 'inf'
        return f'{value:.4g}'
    return str(value)


def write_json(path: Path, summary: Any) -> None:
    """Write a JSON-ready summary (``to_jsonable``) to ``path``."""
    Path(path).write_text(json.dumps(summary, indent=2) + '\n')


def print_summary(summary: dict[str, Any], json_path: str | None = None) -> dict[str, Any]:
    """Print the metrics table of a run (and write its JSON if ``json_path``): what
    ``mower-sim run``, ``mower-launch`` and ``mower-report`` end with. Returns the JSON-ready
    summary."""
    summary = to_jsonable(summary)
    print(summary_table(summary))
    if json_path:
        write_json(Path(json_path), summary)
    return summary


def summary_table(summary: dict[str, Any]) -> str:
    """A two-column text table of every metric of one run."""
    rows = []

    def walk(node: dict[str, Any], prefix: str) -> None:
        for key, value in node.items():
            if isinstance(value, dict):
                walk(value, f'{prefix}{key}.')
            else:
                rows.append((prefix + key, fmt(value)))
    walk(summary, '')
    width = max(len(r[0]) for r in rows)
    return '\n'.join(f'{k:<{width}}  {v}' for k, v in rows)


def reproduction_table(results: dict[tuple[str, str], dict[str, Any]]) -> str:
    """Markdown table "quantity | paper | this project | note" of every reported number."""
    lines = ['| scenario (profile) | quantity | paper | this project | note |',
             '|---|---|---|---|---|']
    for scenario, profile, key, paper, unit, where, note in PAPER_NUMBERS:
        summary = results.get((scenario, profile))
        ours = lookup(summary, key) if summary else None
        paper_txt = f'{fmt(paper)} {unit}' if paper is not None else '-'
        where_txt = f' ({where})' if where != '-' else ''
        lines.append(f'| {scenario} ({profile}) | {key} | {paper_txt}{where_txt} | '
                     f'{fmt(ours)} {unit if ours is not None else ""} | {note} |')
    return '\n'.join(lines)


# The figures' resolution [dots per inch]. A figure is made at the dpi it is saved at, so
# that it is laid out (tight_layout) and saved on one canvas: made at matplotlib's default
# and saved at another, the layout drew a second canvas (5 MB for the tracking figure), which
# --stream --plot paid on top of the run. The tracking figure's canvas is 5.3 MB at 100 dpi.
DPI = 100


def _plt() -> Any:
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    return plt


def _figure(**kw: Any) -> Any:
    """A figure of its own at ``DPI``, outside pyplot: no global state keeps it, and pyplot's
    modules are not loaded for it (``mower-sim bench-lawn`` measures what a figure costs)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    fig = Figure(dpi=DPI, **kw)
    FigureCanvasAgg(fig)          # laid out and saved on the one canvas
    return fig


def plot_motor(result: ScenarioResult, out: Path, title: str) -> None:
    """Figs. 9-13: speed, voltage and sliding variable of each controller."""
    fig = _figure(figsize=(8, 9))
    axes = fig.subplots(3, 1, sharex=True)
    for law, rec in result.motor_runs.items():
        c = {n: rec[:, i] for i, n in enumerate(SINGLE_COLUMNS)}
        axes[0].plot(c['t'], c['speed'], label=law)
        axes[1].plot(c['t'], c['voltage'], label=law)
        if law != 'PID':
            axes[2].plot(c['t'], c['surface'], label=law)
    axes[0].set_ylabel('speed x1 [rad/s]')
    axes[1].set_ylabel('voltage u [V]')
    axes[2].set_ylabel('sliding variable s4 [rad/s^2]')
    axes[2].set_xlabel('t [s]')
    for ax in axes:
        ax.grid(True, alpha=0.3)
        ax.legend(loc='best', fontsize=8)
    axes[0].set_title(title)
    fig.tight_layout()
    fig.savefig(out, dpi=DPI)


# The panels of a tracking figure, as ``plot_tracking_traces`` writes them into the PNG's
# metadata (``Panels``): mower-sim, mower-launch and mower-report draw the same.
TRACKING_PANELS = ('y [m]', 'x_e [m]', 'y_e [m]', 'theta_e [rad]', 'heading [rad]',
                   'left wheel [rad/s]', 'right wheel [rad/s]', 'U_l [V]', 'U_r [V]')


def figure_traces(run: TrackingRun) -> dict[str, np.ndarray]:
    """An offline run's traces under the names ``plot_tracking_traces`` takes."""
    out = {name: run.kin_col(name) for name in
           ('x', 'y', 'x_ref', 'y_ref', 'x_error', 'y_error', 'heading_error', 'theta',
            'desired_heading')}
    out['t_kin'] = run.kin_col('t')
    out['t'] = run.motor_col('t')
    for side in ('left', 'right'):
        for name in ('speed', 'setpoint', 'voltage'):
            out[f'{name}_{side}'] = run.motor_col(f'{name}_{side}')
    out['path_x'], out['path_y'] = _path_xy(run.path, float(out['t_kin'][-1]))
    return out


def observed_figure_traces(arrays: dict[str, np.ndarray], config: Any) -> dict[str, np.ndarray]:
    """Traces observed on the topics (the launcher's monitor, a bag) under the same names.

    The topics carry the errors, not the poses: the reference at each tick is the trajectory's
    own (``reference_at``), the pose is the reference plus the error, and the heading the
    desired heading plus its error (theta_e = theta - theta_d), so the figure shows what the
    controllers saw.
    """
    from mower_control.paths.references import reference_at
    from mower_sim.offline.scenarios import scenario_path
    trajectory = config.build('trajectory_publisher')
    t_kin = arrays['t_kin']
    # A plan that came on the plan topic is not in the configuration: its reference is the
    # tracked pose minus the error (the tracking_error messages carry both).
    path = None if trajectory.path == 'path' and not trajectory.plan.file else \
        scenario_path(config)
    if 'x' in arrays and len(arrays['x']) == len(t_kin):
        ref = np.column_stack([arrays['x'] - arrays['x_error'], arrays['y'] - arrays['y_error']])
    else:
        assert path is not None
        ref = np.array([reference_at(path.segments, path.phases, float(t))[:2]
                        for t in t_kin]).reshape(-1, 2)
    out = {'t_kin': t_kin, 't': arrays['t'], 'x_ref': ref[:, 0], 'y_ref': ref[:, 1],
           'x_error': arrays['x_error'], 'y_error': arrays['y_error'],
           'heading_error': arrays['heading_error'],
           'desired_heading': arrays['desired_heading']}
    out['x'] = out['x_ref'] + out['x_error']
    out['y'] = out['y_ref'] + out['y_error']
    out['theta'] = out['desired_heading'] + out['heading_error']
    for side in ('left', 'right'):
        out[f'speed_{side}'] = arrays[f'speed_{side}']
        out[f'setpoint_{side}'] = arrays[f'setpoint_{side}']
        out[f'voltage_{side}'] = arrays[f'voltage_{side}']
    if path is None:
        out['path_x'], out['path_y'] = out['x_ref'], out['y_ref']
    else:
        out['path_x'], out['path_y'] = _path_xy(path, float(t_kin[-1]) if len(t_kin) else 0.0)
    return out


def _path_xy(path: Any, t_end: float) -> tuple[np.ndarray, np.ndarray]:
    """The reference path (to its end, or as far as the run went on an endless one)."""
    from mower_control.paths.references import reference_at
    end = path.duration if math.isfinite(path.duration) else t_end
    ts = np.linspace(0.0, max(end, 1e-3), 2000)
    xy = np.array([reference_at(path.segments, path.phases, float(t))[:2] for t in ts])
    return xy[:, 0], xy[:, 1]


def plot_tracking_traces(tr: dict[str, np.ndarray], out: Path, title: str,
                         voltage_limit: float, band: float = SETTLED_BAND) -> None:
    """The tracking figure (Figs. 14-15 and more): path against the reference, the errors in
    their bands, heading against the desired heading, wheel speeds against their setpoints,
    voltages with the battery's clamp; one unit per axis."""
    fig = _figure(figsize=(12, 11))
    grid = fig.add_gridspec(5, 2)
    ax = fig.add_subplot(grid[0:2, 0])
    ax.plot(tr['path_x'], tr['path_y'], 'k--', lw=1, label='reference')
    ax.plot(tr['x'], tr['y'], lw=1, label='robot')
    ax.set_aspect('equal', adjustable='datalim')
    ax.set_xlabel('x [m]')
    ax.set_ylabel(TRACKING_PANELS[0])
    ax.legend(fontsize=8)
    ax.set_title(title)
    t = tr['t_kin']
    for i, name in enumerate(('x_error', 'y_error', 'heading_error')):
        a = fig.add_subplot(grid[i, 1])
        a.plot(t, tr[name], lw=1)
        a.axhspan(-band, band, color='g', alpha=0.15, label=f'band +-{band:g}')
        a.set_ylabel(TRACKING_PANELS[1 + i])
        a.set_ylim(-10 * band, 10 * band)
        a.grid(True, alpha=0.3)
    a.legend(fontsize=8, loc='upper right')
    a = fig.add_subplot(grid[3, 1])
    a.plot(t, tr['theta'], lw=1, label='theta')
    a.plot(t, tr['desired_heading'], lw=1, ls='--', label='theta_d')
    a.set_ylabel(TRACKING_PANELS[4])
    a.legend(fontsize=8)
    a.grid(True, alpha=0.3)
    tm = tr['t']
    for i, side in enumerate(('left', 'right')):
        a = fig.add_subplot(grid[2 + i, 0])
        a.plot(tm, tr[f'speed_{side}'], lw=0.8, label='speed')
        a.plot(tm, tr[f'setpoint_{side}'], lw=0.8, ls='--', label='setpoint')
        a.set_ylabel(TRACKING_PANELS[5 + i])
        a.legend(fontsize=8)
        a.grid(True, alpha=0.3)
    for i, side in enumerate(('left', 'right')):
        a = fig.add_subplot(grid[4, i])
        a.plot(tm, tr[f'voltage_{side}'], lw=0.7)
        if voltage_limit > 0.0:
            for sign in (-1, 1):
                a.axhline(sign * voltage_limit, color='r', lw=0.8, ls=':')
        a.set_ylabel(TRACKING_PANELS[7 + i])
        a.set_xlabel('t [s]')
        a.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(out, dpi=DPI, metadata={'Panels': '|'.join(TRACKING_PANELS)})


def plot_tracking(result: ScenarioResult, out: Path, title: str,
                  voltage_limit: float) -> None:
    """The tracking figure of an offline run."""
    if result.tracking is None:
        raise ValueError(f'{title}: not a tracking run, no path to plot')
    plot_tracking_traces(figure_traces(result.tracking), out, title, voltage_limit)


def _fill(ax: Any, geom: Any, **style: Any) -> None:
    """Fill a shapely (multi)polygon, holes left open (one legend entry)."""
    from matplotlib.patches import PathPatch
    from matplotlib.path import Path as MplPath
    for k, poly in enumerate(getattr(geom, 'geoms', [geom])):
        if k:
            style['label'] = None
        if poly.is_empty or poly.geom_type != 'Polygon':
            continue
        rings = [np.asarray(poly.exterior.coords)] + [np.asarray(r.coords)
                                                      for r in poly.interiors]
        verts = np.concatenate(rings)
        codes = np.concatenate([[MplPath.MOVETO] + [MplPath.LINETO] * (len(r) - 1)
                                for r in rings])
        ax.add_patch(PathPatch(MplPath(verts, codes), **style))


def plot_lawn(trajectory: Any, t: np.ndarray, x: np.ndarray, y: np.ndarray, out: Path,
              title: str) -> dict[str, Any]:
    """The coverage figure of a lawn run (``draw_lawn``) from its tracked path. Returns the
    coverage figures."""
    from mower_sim.offline.scenarios import lawn_coverage
    figures, plan, mowed, missed = lawn_coverage(trajectory, t, x, y)
    draw_lawn(figures, plan, mowed, missed, x, y, out, title)
    return figures


def draw_lawn(figures: dict[str, Any], plan: Any, mowed: Any, missed: Any, x: np.ndarray,
              y: np.ndarray, out: Path, title: str) -> None:
    """The coverage figure: the lawn and its keep-out zones (grown by the robot's half width
    and clearance, dashed), the plan, the tracked path ``(x, y)``, the mowed area and the
    missed patches, each largest one marked at its point inside."""
    fig = _figure(figsize=(8, 7))
    ax = fig.subplots()
    _fill(ax, mowed, facecolor='#b8e0a8', edgecolor='none', label='mowed')
    _fill(ax, missed, facecolor='#e8484880', edgecolor='#c02020', lw=0.5, label='missed')
    ax.plot(*plan.lawn.exterior.xy, 'k-', lw=1.5, label='lawn')
    for k, zone in enumerate(plan.keep_outs):
        _fill(ax, zone, facecolor='#8a6a4a', edgecolor='k', label='keep-out' if k == 0 else None)
    for k, ring in enumerate(plan.free.interiors):
        ax.plot(*ring.xy, 'k--', lw=0.7, label='inflated keep-out' if k == 0 else None)
    x0, y0, x1, y1 = plan.lawn.bounds
    poses = plan_polyline(plan.path.segments, max(0.02, max(x1 - x0, y1 - y0) / 2000))
    ax.plot(poses[:, 0], poses[:, 1], '-', color='#3060c0', lw=0.5, label='plan')
    ax.plot(x, y, '-', color='#202020', lw=0.4, alpha=0.6, label='tracked')
    patches = figures.get('missed_patches', [])
    if patches:
        ax.plot([p['x'] for p in patches], [p['y'] for p in patches], 'x', color='#c02020',
                ms=7, label='largest missed patches')
    ax.set_aspect('equal')
    ax.set_xlabel('x [m]')
    ax.set_ylabel('y [m]')
    ax.set_title(f'{title}: {100 * figures["covered_fraction"]:.1f} % of '
                 f'{figures["mowable_area_m2"]:.1f} m² mowed, '
                 f'{figures["missed_area_m2"]:.2f} m² missed')
    ax.legend(loc='upper right', fontsize=7)
    fig.tight_layout()
    # What the figure shows, in its PNG's metadata (``Layers``), as its legend names it.
    layers = '|'.join(ax.get_legend_handles_labels()[1])
    fig.savefig(out, dpi=DPI, metadata={'Layers': layers})


def plan_polyline(segments: np.ndarray, spacing: float, block: int = 256) -> np.ndarray:
    """A segment table as points to draw, each segment ended by a NaN row (matplotlib breaks
    the line there): a line's two ends, a curve's points ``spacing`` [m] apart. Sampled
    ``block`` segments at a time, so a hectare's tens of thousands of segments take the
    memory of their points, not of the longest stripe's count times their number."""
    from mower_control.paths.references import sample_segments
    seg = segments[np.isfinite(segments[:, 1])]
    line = (seg[:, 5] == 0.0) & (seg[:, 6] == 0.0)
    gap = np.full((1, 2), np.nan)
    parts = []
    for group, step in ((seg[line], math.inf), (seg[~line], spacing)):
        for at in range(0, len(group), block):
            chunk = group[at:at + block]
            pts = sample_segments(chunk, step).reshape(len(chunk), -1, 2)
            parts.append(np.concatenate([pts, np.broadcast_to(gap, (len(chunk), 1, 2))],
                                        axis=1).reshape(-1, 2))
    return np.concatenate(parts) if parts else np.zeros((0, 2))


def plot(result: ScenarioResult, config: Any, out: Path, title: str) -> None:
    """The figure that fits the result's kind (``config``: the run's, for its clamp); a lawn
    run also gets its coverage figure, ``<out>_coverage.png``."""
    if result.tracking is not None:
        plot_tracking(result, out, title, config.build('left_motor_controller').voltage_limit)
        trajectory = config.build('trajectory_publisher')
        if trajectory.path == 'lawn':
            run = result.tracking
            plot_lawn(trajectory, run.kin_col('t'), run.kin_col('x'), run.kin_col('y'),
                      coverage_figure(out), title)
    else:
        plot_motor(result, out, title)


def plot_streamed(figure: Any, path: Any, config: Any, out: Path, title: str) -> None:
    """The figures of a streamed run (``stream_figure.StreamFigure``; ``path``: the run's
    reference path, None if unknown) as ``plot`` draws a whole run's: the time traces as
    their envelopes, the tracked path thinned, and for a lawn the coverage figure from the
    run's own meter."""
    import gc
    # A figure's objects are cycles: collected before the next is drawn, the two figures take
    # the memory of one (mower-sim bench-lawn measures it).
    gc.collect()
    traces = figure.traces()
    t_end = float(traces['t_kin'][-1]) if len(traces['t_kin']) else 0.0
    if path is None:                  # a plan that came on the plan topic: the path tracked
        traces['path_x'], traces['path_y'] = traces['x'], traces['y']
    else:
        traces['path_x'], traces['path_y'] = _path_xy(path, t_end)
    plot_tracking_traces(traces, out, title + ' (streamed: envelopes)',
                         config.build('left_motor_controller').voltage_limit)
    gc.collect()
    meter = figure.score.coverage
    if meter is not None:
        figures, mowed, missed = meter.result()
        draw_lawn(figures, meter.plan, mowed, missed, traces['x'], traces['y'],
                  coverage_figure(out), title)


def coverage_figure(out: Path) -> Path:
    """Where the coverage figure of a run whose figure goes to ``out`` is written."""
    return out.with_name(out.stem + '_coverage' + out.suffix)


def to_jsonable(value: Any) -> Any:
    """Floats as floats (inf and nan as null), numpy scalars as Python numbers."""
    if isinstance(value, dict):
        return {k: to_jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_jsonable(v) for v in value]
    if isinstance(value, (np.floating, float)):
        f = float(value)
        return f if math.isfinite(f) else None
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.bool_):
        return bool(value)
    return value
