"""Tables and figures of scenario results (matplotlib, Agg backend)."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from mower_sim.paper_values import PAPER_NUMBERS
from mower_sim.scenarios import ScenarioResult
from mower_sim.simulator import SINGLE_COLUMNS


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


def _plt() -> Any:
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    return plt


def plot_motor(result: ScenarioResult, out: Path, title: str) -> None:
    """Figs. 9-13: speed, voltage and sliding variable of each controller."""
    plt = _plt()
    fig, axes = plt.subplots(3, 1, figsize=(8, 9), sharex=True)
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
    fig.savefig(out, dpi=110)
    plt.close(fig)


def plot_tracking(result: ScenarioResult, out: Path, title: str) -> None:
    """Figs. 14-15: path, errors, voltages."""
    plt = _plt()
    run = result.tracking
    if run is None:
        raise ValueError(f'{title}: not a tracking run, no path to plot')
    fig = plt.figure(figsize=(11, 10))
    grid = fig.add_gridspec(4, 2)
    ax = fig.add_subplot(grid[0:2, 0])
    ax.plot(run.kin_col('x_ref'), run.kin_col('y_ref'), 'k--', lw=1, label='reference')
    ax.plot(run.kin_col('x'), run.kin_col('y'), lw=1, label='robot')
    ax.set_aspect('equal')
    ax.set_xlabel('x [m]')
    ax.set_ylabel('y [m]')
    ax.legend(fontsize=8)
    ax.set_title(title)
    t = run.kin_col('t')
    for i, (name, label) in enumerate((('x_error', 'x_e [m]'), ('y_error', 'y_e [m]'),
                                       ('heading_error', 'theta_e [rad]'))):
        a = fig.add_subplot(grid[i, 1])
        a.plot(t, run.kin_col(name), lw=1)
        a.axhspan(-0.01, 0.01, color='g', alpha=0.15)
        a.set_ylabel(label)
        a.set_ylim(-0.1, 0.1)
        a.grid(True, alpha=0.3)
    a = fig.add_subplot(grid[3, 1])
    a.plot(t, run.kin_col('theta'), lw=1, label='theta')
    a.plot(t, run.kin_col('desired_heading'), lw=1, ls='--', label='theta_d')
    a.set_ylabel('heading [rad]')
    a.set_xlabel('t [s]')
    a.legend(fontsize=8)
    tm = run.motor_col('t')
    for i, side in enumerate(('left', 'right')):
        a = fig.add_subplot(grid[2 + i, 0])
        a.plot(tm, run.motor_col(f'voltage_{side}'), lw=0.7)
        a.set_ylabel(f'U_{side[0]} [V]')
        a.grid(True, alpha=0.3)
    a.set_xlabel('t [s]')
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def plot(result: ScenarioResult, out: Path, title: str) -> None:
    """The figure that fits the result's kind."""
    if result.tracking is not None:
        plot_tracking(result, out, title)
    else:
        plot_motor(result, out, title)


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
