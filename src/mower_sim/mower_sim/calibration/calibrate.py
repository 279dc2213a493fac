"""``mower-calibrate BAG [--out model.yaml] [--plot OUT.png]``: the motors' model from a bag.

The bag is a calibration run (``mower-launch --scenario calibrate --no-plant --record BAG``,
docs/calibration.md): the encoder samples on ``joint_states`` and the voltage that answered each
one on ``<wheel>_wheel/voltage``. For each wheel ``mower_sim.calibration.identification`` fits a,
b, c of (18) with 95 % intervals; the three constants voltage and speed cannot give (R, k_v, J)
come from the command line (a multimeter, the datasheet). The output is a ROS 2 parameter file for
the motor controllers' ``model:`` block, and a figure of measured against fitted speeds.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
import yaml

from mower_control.errors import MowerError
from mower_control.laws.motor_model import MotorParams
from mower_msgs_py import topics
from mower_msgs_py.bags import read_messages, stamp_ns
from mower_msgs_py.errors import EXIT_BAD_INPUT
from mower_sim.command import Parser
from mower_sim.calibration.identification import (Identified, identify, physical_model,
                                                  with_initial_state)
from mower_sim.reports.outputs import output_file

MAX_FILLED_GAP = 2       # periods: lost reports between two equal ones taken as that voltage


class CalibrationRecord(NamedTuple):
    """What a calibration bag holds, by stamp [ns] (``read_record``)."""
    speeds: dict[int, dict[str, float]]      # sample stamp -> {joint: speed [rad/s]}
    sent: dict[int, int]                     # sample stamp -> when the bag received it
    applied: dict[int, dict[str, float]]     # sample stamp -> the driver's report [V]
    volts: dict[str, dict[int, float]]       # wheel -> {sample stamp answered: voltage [V]}
    received: dict[str, dict[int, int]]      # wheel -> {sample stamp answered: received at}


def read_calibration(path: Path) -> dict[str, tuple[np.ndarray, np.ndarray, float]]:
    """``{wheel: (speed, voltage, dt)}`` on the grid of sample periods from the first answered
    sample: ``speed[k]`` (NaN if that sample is not in the bag) and ``voltage[k]``, the
    voltage the driver held from sample k to k + 1.

    A driver that reports what it applied (docs/hardware.md: ``effort`` of sample k + 1, the
    voltages held over the period it ends) is taken at its word (``held_voltages``); the
    hardware emulator and ``sim_plant`` do. For a driver that does not, the held voltage is
    reconstructed from the commands (``reconstructed_voltage``)."""
    record = read_record(path)
    stamps = np.array(sorted(record.speeds), dtype=np.int64)
    if len(stamps) < 2:
        raise MowerError(f'{path}: no joint_states samples: is it a calibration run '
                         '(mower-launch --scenario calibrate --record)?')
    period = int(np.median(np.diff(stamps)))
    out = {}
    for wheel in topics.WHEELS:
        answered = sorted(record.volts[wheel])
        if len(answered) < 2:
            raise MowerError(f'{path}: no {wheel} wheel voltages: is it a calibration run '
                             '(mower-launch --scenario calibrate --record)?')
        first, last = answered[0], max(answered[-1], int(stamps[-1]))
        count = (last - first) // period + 1
        k_of = {int(x): int(round((int(x) - first) / period)) for x in stamps}
        speed, reported = gridded(record, topics.JOINTS[wheel], k_of, count)
        voltage = reconstructed_voltage(record, wheel, k_of, count, period)
        out[wheel] = (speed, held_voltages(voltage, reported), period * 1e-9)
    return out


def read_record(path: Path) -> CalibrationRecord:
    """The encoder samples on ``joint_states`` and the voltages on ``<wheel>_wheel/voltage``
    of a bag (``mower_msgs_py.bags``, the suite's one bag reader)."""
    record = CalibrationRecord({}, {}, {}, {w: {} for w in topics.WHEELS},
                               {w: {} for w in topics.WHEELS})
    for topic, log_time, msg in read_messages(path, lambda topic, kind: _wheel_of(topic) != ''):
        stamp = stamp_ns(msg)
        wheel = _wheel_of(topic)
        if wheel == topics.JOINT_STATES:
            record.speeds[stamp] = dict(zip(msg.name, msg.velocity))
            record.sent[stamp] = log_time
            if len(msg.effort) == len(msg.name):
                record.applied[stamp] = dict(zip(msg.name, msg.effort))
        elif len(msg.effort) == 1:
            record.volts[wheel][stamp] = float(msg.effort[0])
            record.received[wheel][stamp] = log_time
    return record


def _wheel_of(topic: str) -> str:
    """``joint_states``, the wheel of a ``<wheel>_wheel/voltage`` topic, or ''."""
    leaf = topic.rsplit('/', 2)
    if leaf[-1] == topics.JOINT_STATES:
        return topics.JOINT_STATES
    if len(leaf) > 1 and leaf[-1] == 'voltage' and leaf[-2].endswith('_wheel') and \
            leaf[-2][:-len('_wheel')] in topics.WHEELS:
        return leaf[-2][:-len('_wheel')]
    return ''


def gridded(record: CalibrationRecord, joint: str, k_of: dict[int, int], count: int
            ) -> tuple[np.ndarray, np.ndarray]:
    """One row per sample period: the speed where the sample was recorded and the voltage the
    driver reports it held over period k (in the report of sample k + 1); NaN where absent."""
    speed = np.full(count, np.nan)
    reported = np.full(count, np.nan)
    for x, k in k_of.items():
        if 0 <= k < count and joint in record.speeds[x]:
            speed[k] = record.speeds[x][joint]
    for x, report in record.applied.items():
        k = k_of[x] - 1
        if 0 <= k < count:
            reported[k] = report.get(joint, math.nan)
    return speed, reported


def reconstructed_voltage(record: CalibrationRecord, wheel: str, k_of: dict[int, int],
                          count: int, period: int) -> np.ndarray:
    """The voltage held over each period, for a driver that does not report it.

    A driver applies the newest voltage it has received, so an answer that arrives after the
    next sample was taken acts one period later, and on a busy computer a few per cent do. The
    bag's receive times (on one clock, the computer's) tell which: the voltage of period k is
    the newest one received before sample k + 1 went out, which is when the driver read it.
    That is an estimate: a driver that runs late reads its voltages at other times than the
    recorder saw its samples, and only its own report is exact."""
    volts, received = record.volts[wheel], record.received[wheel]
    answered = sorted(volts)
    # When each sample went out (the driver reads the voltage just before): its receive time
    # in the bag; for a sample the bag lost, interpolated between its neighbours' (a driver
    # whose clock drifts from the computer's moves the delay), and one period per sample
    # beyond the ends.
    ks = np.array(list(k_of.values()), dtype=float)
    times = np.array([record.sent[x] for x in k_of], dtype=float)
    grid = np.arange(count + 1, dtype=float)
    out_at = np.interp(grid, ks, times)
    out_at += np.clip(grid - ks[-1], 0.0, None) * period
    out_at -= np.clip(ks[0] - grid, 0.0, None) * period
    # In order of arrival; each acts from the period in which it arrived, or from its own
    # sample's period if it arrived in time (never before its sample).
    arrival = np.array([max(received[s], s) for s in answered], dtype=np.int64)
    order = np.argsort(arrival, kind='stable')
    values = np.array([volts[s] for s in answered])[order]
    held = np.searchsorted(arrival[order], out_at[1:], side='right') - 1
    return np.where(held >= 0, values[np.maximum(held, 0)], 0.0)


def held_voltages(reconstructed: np.ndarray, reported: np.ndarray) -> np.ndarray:
    """The voltage held over each period, from the driver's reports (finite where the bag
    has them) or, for a driver that reports none, from the reconstruction.

    A report the bag lost is a period of unknown voltage (NaN: ``identify`` cuts the record
    there), except a gap of at most ``MAX_FILLED_GAP`` periods between two equal reports: the
    excitation changes its voltage once per bit of the sequence (20 ms) at most, so such a
    gap held that voltage. The reconstruction is not used to fill gaps: when the driver runs
    late, its timing is what the receive times get wrong."""
    known = np.isfinite(reported)
    if not known.any():
        return reconstructed
    idx = np.arange(len(reported))
    before = np.maximum.accumulate(np.where(known, idx, -1))
    after = np.minimum.accumulate(np.where(known, idx, len(idx))[::-1])[::-1]
    inner = (before >= 0) & (after < len(idx))
    prev = reported[np.where(inner, before, 0)]
    nxt = reported[np.where(inner, after, 0)]
    fill = ~known & inner & (prev == nxt) & (after - before - 1 <= MAX_FILLED_GAP)
    out = reported.copy()
    out[fill] = prev[fill]
    return out


def parameter_file(models: dict[str, MotorParams], fits: dict[str, Identified],
                   source: str) -> str:
    """The ROS 2 parameter file of both motor controllers' ``model:`` blocks."""
    lines = [f'# Motor models identified by mower-calibrate from {source}.',
             '# a, b, c of (18) with 95 % intervals; R, k_v and J as given (not identifiable',
             '# from voltage and speed), L, B and k_t solved from them.']
    doc: dict[str, Any] = {}
    for wheel, m in models.items():
        f = fits[wheel]
        lines.append(f'# {wheel}: a = {f.a:.5g} +- {f.ci_a:.2g} 1/s, b = {f.b:.5g} +- '
                     f'{f.ci_b:.2g} 1/s^2, c = {f.c:.5g} +- {f.ci_c:.2g} rad/(V s^3)')
        doc[f'{wheel}_motor_controller'] = {'ros__parameters': {'model': {
            'resistance': m.resistance, 'inductance': m.inductance, 'inertia': m.inertia,
            'emf_constant': m.emf_constant, 'torque_constant': m.torque_constant,
            'damping': m.damping}}}
    return '\n'.join(lines) + '\n' + yaml.safe_dump(doc, sort_keys=False)


def plot_fits(records: dict[str, tuple[np.ndarray, np.ndarray, float]],
              fits: dict[str, Identified], out: Path) -> None:
    from mower_sim.reports.scenario_report import _plt
    plt = _plt()
    fig, axes = plt.subplots(2, 2, figsize=(12, 6.5), sharex=True)
    for col, wheel in enumerate(records):
        speed, voltage, dt = records[wheel]
        f = fits[wheel]
        t = np.arange(len(speed)) * dt
        axes[0, col].plot(t, speed, lw=0.6, label='measured')
        fitted = with_initial_state(f.a, f.b, f.c, voltage, dt, speed, np.isfinite(speed))
        axes[0, col].plot(t, fitted, lw=0.8, ls='--',
                          label=f'fitted (rms {f.rms_residual:.3g} rad/s)')
        axes[0, col].set_ylabel(f'{wheel} speed [rad/s]')
        axes[0, col].legend(fontsize=8)
        axes[0, col].set_title(f'{wheel}: a = {f.a:.4g}, b = {f.b:.4g}, c = {f.c:.4g}')
        axes[1, col].plot(t, voltage, lw=0.6)
        axes[1, col].set_ylabel(f'{wheel} voltage [V]')
        axes[1, col].set_xlabel('t [s]')
        for ax in axes[:, col]:
            ax.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def build_parser() -> Parser:
    nominal = MotorParams()
    parser = Parser(prog='mower-calibrate', description=__doc__)
    parser.add_argument('bag', help='a calibration run\'s bag folder')
    parser.add_argument('--out', type=output_file, metavar='model.yaml',
                        help='write the parameter file')
    parser.add_argument('--plot', type=output_file, metavar='OUT.png',
                        help='measured against fitted speeds')
    parser.add_argument('--resistance', type=float, default=nominal.resistance,
                        help='winding resistance R [Ohm] (a multimeter); default %(default)s')
    parser.add_argument('--emf-constant', type=float, default=nominal.emf_constant,
                        help='back-EMF constant k_v [V s/rad] (datasheet); default %(default)s')
    parser.add_argument('--inertia', type=float, default=nominal.inertia,
                        help='inertia J [kg m^2] (datasheet; the controllers use only a, b, c)'
                             '; default %(default)s')
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        records = read_calibration(Path(args.bag))
        fits = {w: identify(*records[w]) for w in records}
        models = {w: physical_model(f.a, f.b, f.c, args.resistance, args.emf_constant,
                                    args.inertia) for w, f in fits.items()}
    except MowerError as err:
        print(f'mower-calibrate: refused: {err}', file=sys.stderr)
        return EXIT_BAD_INPUT
    print('| wheel | a [1/s] | b [1/s^2] | c [rad/(V s^3)] | rms residual [rad/s] |')
    print('|---|---|---|---|---|')
    for w, f in fits.items():
        print(f'| {w} | {f.a:.5g} +- {f.ci_a:.2g} | {f.b:.5g} +- {f.ci_b:.2g} | '
              f'{f.c:.5g} +- {f.ci_c:.2g} | {f.rms_residual:.3g} |')
    text = parameter_file(models, fits, args.bag)
    if args.out:
        Path(args.out).write_text(text)
    else:
        print(text)
    if args.plot:
        plot_fits(records, fits, Path(args.plot))
    return 0


if __name__ == '__main__':
    sys.exit(main())
