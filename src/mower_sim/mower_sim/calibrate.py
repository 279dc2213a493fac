"""``mower-calibrate BAG [--out model.yaml] [--plot OUT.png]``: the motors' model from a bag.

The bag is a calibration run (``mower-launch --scenario calibrate --no-plant --record BAG``,
README "Calibration"): the encoder samples on ``joint_states`` and the voltage that answered
each one on ``<wheel>_wheel/voltage``. For each wheel ``mower_sim.identification`` fits a, b, c
of (18) with 95 % intervals; the three constants voltage and speed cannot give (R, k_v, J) come
from the command line (a multimeter, the datasheet). The output is a ROS 2 parameter file for
the motor controllers' ``model:`` block, and a figure of measured against fitted speeds.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from mower_control.errors import MowerError
from mower_control.motor_model import MotorParams
from mower_msgs_py import topics
from mower_sim.command import Parser
from mower_sim.identification import (Identified, identify, physical_model,
                                      with_initial_state)

EXIT_REFUSED = 2


def read_calibration(path: Path) -> dict[str, tuple[np.ndarray, np.ndarray, float]]:
    """``{wheel: (speed, voltage, dt)}`` on the grid of sample periods from the first answered
    sample: ``speed[k]`` (NaN if that sample is not in the bag) and ``voltage[k]``, the
    voltage the driver held from sample k to k + 1.

    A driver applies the newest voltage it has received. An answer that arrives after the
    next sample was taken acts one period later; on a busy computer a few per cent do. The
    bag's receive times (on one clock, the computer's) tell which: the voltage of period k is
    the newest one received before sample k + 1 went out, which is when the driver read it."""
    from rosbags.rosbag2 import Reader, ReaderError
    from mower_sim.bag import TYPESTORE
    path = Path(path)
    if not (path / 'metadata.yaml').is_file():
        raise MowerError(f'{path}: not a rosbag2 bag (no metadata.yaml)')
    speeds: dict[int, dict[str, float]] = {}
    volts: dict[str, dict[int, float]] = {w: {} for w in topics.WHEELS}
    received: dict[str, dict[int, int]] = {w: {} for w in topics.WHEELS}   # stamp -> log time
    sent: dict[int, int] = {}                          # sample stamp -> its log time
    try:
        with Reader(path) as reader:
            for conn, log_time, raw in reader.messages():
                leaf = conn.topic.rsplit('/', 2)
                if leaf[-1] == topics.JOINT_STATES:
                    msg: Any = TYPESTORE.deserialize_cdr(raw, conn.msgtype)
                    stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
                    speeds[stamp] = dict(zip(msg.name, msg.velocity))
                    sent[stamp] = int(log_time)
                elif leaf[-1] == 'voltage' and leaf[-2].endswith('_wheel'):
                    wheel = leaf[-2][:-len('_wheel')]
                    if wheel in volts:
                        msg = TYPESTORE.deserialize_cdr(raw, conn.msgtype)
                        stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
                        if len(msg.effort) == 1:
                            volts[wheel][stamp] = float(msg.effort[0])
                            received[wheel][stamp] = int(log_time)
    except (ReaderError, OSError, KeyError, ValueError) as err:
        raise MowerError(f'{path}: cannot be read as a rosbag2 bag ({err})') from None
    out = {}
    stamps = np.array(sorted(speeds), dtype=np.int64)
    if len(stamps) < 2:
        raise MowerError(f'{path}: no joint_states samples: is it a calibration run '
                         '(mower-launch --scenario calibrate --record)?')
    period = int(np.median(np.diff(stamps)))
    for wheel in topics.WHEELS:
        joint = topics.JOINTS[wheel]
        answered = sorted(volts[wheel])
        if len(answered) < 2:
            raise MowerError(f'{path}: no {wheel} wheel voltages: is it a calibration run '
                             '(mower-launch --scenario calibrate --record)?')
        # One row per sample period from the first answered sample: the speed where the
        # sample was recorded (NaN where it was not), the voltage held as the driver held it.
        first, last = answered[0], max(answered[-1], int(stamps[-1]))
        count = (last - first) // period + 1
        speed = np.full(count, np.nan)
        # When each sample went out (the driver reads the voltage just before): its receive
        # time in the bag, or, for a sample the bag lost, its stamp plus the median delay.
        lag = int(np.median([sent[int(s)] - s for s in stamps]))
        out_at = first + np.arange(count + 1, dtype=np.int64) * period + lag
        for s in stamps[stamps >= first]:
            k = int(round((s - first) / period))
            if k <= count:
                out_at[k] = sent[int(s)]
            if k < count and joint in speeds[int(s)]:
                speed[k] = speeds[int(s)][joint]
        # In order of arrival; each acts from the period in which it arrived, or from its own
        # sample's period if it arrived in time (never before its sample).
        arrival = np.array([max(received[wheel][s], s) for s in answered], dtype=np.int64)
        order = np.argsort(arrival, kind='stable')
        values = np.array([volts[wheel][s] for s in answered])[order]
        held = np.searchsorted(arrival[order], out_at[1:], side='right') - 1
        voltage = np.where(held >= 0, values[np.maximum(held, 0)], 0.0)
        out[wheel] = (speed, voltage, period * 1e-9)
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
    from mower_sim.report import _plt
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
    parser.add_argument('--out', metavar='model.yaml', help='write the parameter file')
    parser.add_argument('--plot', metavar='OUT.png', help='measured against fitted speeds')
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
        return EXIT_REFUSED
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
