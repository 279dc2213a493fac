"""``mower-launch``'s command line: its options, the checks made before anything starts,
the folder of a run's node logs, and the progress line's stream."""

from __future__ import annotations

import argparse
import math
import os
import shutil
import tempfile
import time
from pathlib import Path
from typing import Any

from mower_sim.command import Parser
from mower_sim.config.files import add_config_arguments, scenario_help
from mower_sim.config.layouts import LAYOUTS, namespace_problem
from mower_sim.reports.outputs import output_file

DESCRIPTION = '``mower-launch``: run the node graph, watch it on its topics, report like ' \
    '``mower-sim``.'
# ROS 2 domain ids that Fast DDS maps to ports on every platform (0 ... 232).
MAX_DOMAIN_ID = 232
# Runs whose node logs are kept in the log folder (the newest; older ones are removed).
KEEP_RUNS = 20


def build_parser() -> argparse.ArgumentParser:
    p = Parser(prog='mower-launch', description=DESCRIPTION)
    p.add_argument('--scenario', default='detour', help=scenario_help('detour'))
    add_config_arguments(p)
    p.add_argument('--namespace', default='', help='namespace of every node and topic')
    p.add_argument('--domain-id', type=int, default=None, help='ROS_DOMAIN_ID of the run')
    p.add_argument('--pacing', choices=('lockstep', 'realtime'), default='lockstep',
                   help='lockstep: the plant steps once every node answered (deterministic, equal '
                        'to mower-sim); realtime: the wall clock paces the plant (default: '
                        'lockstep; realtime with --no-plant)')
    p.add_argument('--duration', type=float, default=0.0,
                   help='simulated seconds (lockstep) or wall seconds from the first sample '
                        '(realtime); default: the scenario\'s, or the whole path')
    p.add_argument('--no-plant', action='store_true',
                   help='start everything but sim_plant (a hardware driver provides it)')
    p.add_argument('--layout', choices=LAYOUTS, default=None,
                   help='processes: one per node; wheels: the plant (or driver) and both '
                        'motor controllers in one process, the others in their own; all: '
                        'every node in one process (default: all)')
    p.add_argument('--compose', nargs='?', const='all', choices=('all', 'wheels'),
                   default=None, help='short for --layout all (or --compose wheels)')
    p.add_argument('--driver', metavar='MODULE:CLASS', default='',
                   help='with --no-plant and --layout wheels: a hardware driver node class '
                        'hosted in the wheel loop process in the plant\'s place')
    p.add_argument('--json', type=output_file, metavar='OUT', help='write the metrics as JSON')
    p.add_argument('--traces', type=output_file, metavar='OUT.npz',
                   help='write the observed traces')
    p.add_argument('--plot', type=output_file, metavar='OUT.png',
                   help="the figure of the run, as mower-sim run --plot draws it, from what the "
                        "monitor observed")
    p.add_argument('--record', metavar='DIR',
                   help='write a rosbag2 bag (MCAP) of every topic into DIR (must not exist)')
    p.add_argument('--log-dir', metavar='DIR',
                   help='keep the parameter file and each node\'s log here (default: a '
                        f'folder of the run\'s own under ROS_LOG_DIR or ~/.ros/log, the '
                        f'newest {KEEP_RUNS} runs kept)')
    p.add_argument('--stream', action='store_true',
                   help='score chunk by chunk and write --traces as the run goes, as mower-sim '
                        'run --stream does: the memory of a chunk for a mission of hours (the '
                        'same metrics, no steady-state jitter; with --plot the figure is '
                        'gathered chunk by chunk too)')
    p.add_argument('--live', nargs='?', type=int, const=8765, default=None, metavar='PORT',
                   help='serve the run to Foxglove as it goes (Foxglove WebSocket, port 8765 '
                        'by default, 0: a free one; open config/foxglove/mower_live.json); '
                        'an observer: it drops what it cannot send, and counts it')
    p.add_argument('--live-host', default='127.0.0.1', metavar='HOST',
                   help='the address --live listens on (default: localhost only; 0.0.0.0: '
                        'every interface)')
    p.add_argument('--no-progress', dest='progress', action='store_false',
                   help='no progress line on stderr')
    return p


def log_root() -> Path:
    """Where ROS 2 keeps logs: ``ROS_LOG_DIR``, else ``ROS_HOME/log``, else ``~/.ros/log``."""
    if os.environ.get('ROS_LOG_DIR'):
        return Path(os.environ['ROS_LOG_DIR']).expanduser()
    home = os.environ.get('ROS_HOME') or str(Path.home() / '.ros')
    return Path(home).expanduser() / 'log'


def run_log_dir() -> Path:
    """A new folder for this run's parameter file and node logs under ``log_root()``,
    named by its start time and process id; the oldest beyond ``KEEP_RUNS`` are removed."""
    root = log_root()
    root.mkdir(parents=True, exist_ok=True)
    prune_runs(root, KEEP_RUNS - 1)
    stamp = time.strftime('%Y-%m-%d-%H-%M-%S')
    return Path(tempfile.mkdtemp(prefix=f'mower-launch-{stamp}-{os.getpid()}-', dir=root))


def prune_runs(root: Path, keep: int) -> list[Path]:
    """Remove the oldest ``mower-launch-*`` run folders in ``root`` beyond the newest
    ``keep``, except those of a launcher still running (its pid is in the name); return the
    removed ones."""
    runs = sorted((p for p in root.glob('mower-launch-*') if p.is_dir()),
                  key=lambda p: p.stat().st_mtime)
    removed = []
    for old in runs[:max(len(runs) - keep, 0)]:
        parts = old.name.split('-')
        pid = int(parts[8]) if len(parts) > 8 and parts[8].isdigit() else 0
        if pid and pid != os.getpid() and Path(f'/proc/{pid}').exists():
            continue                      # another launcher's run, still going
        shutil.rmtree(old, ignore_errors=True)
        removed.append(old)
    return removed


def command_line_problem(args: argparse.Namespace) -> str | None:
    """What is wrong with the options that no parameter file decides, before anything
    starts; None if nothing."""
    if not math.isfinite(args.duration) or args.duration < 0.0:
        return f'--duration {args.duration}: must be >= 0 s (0: the whole scenario)'
    ns = namespace_problem(args.namespace)
    if ns:
        return f'--namespace {args.namespace!r}: {ns}'
    if args.domain_id is not None and not 0 <= args.domain_id <= MAX_DOMAIN_ID:
        return f'--domain-id {args.domain_id}: must be 0 ... {MAX_DOMAIN_ID}'
    if args.record and Path(args.record).exists():
        return f'--record {args.record}: exists already (a bag is written into a new folder)'
    if args.record and not Path(args.record).absolute().parent.is_dir():
        return f'--record {args.record}: its parent folder does not exist'
    if args.live is not None and not 0 <= args.live <= 65535:
        return f'--live {args.live}: a TCP port, 0 ... 65535 (0: a free one)'
    # --json, --traces and --plot were checked as they were read (outputs.output_file).
    if args.log_dir and Path(args.log_dir).exists() and not Path(args.log_dir).is_dir():
        return f'--log-dir {args.log_dir}: is a file'
    return None


class ProgressStream:
    """``sys.stderr`` while a progress line may be open: text that is not the progress line
    itself (an error, a warning, a traceback) starts on a line of its own."""

    def __init__(self, stream: Any) -> None:
        self.stream = stream
        self.open = False           # a progress line was written and not ended

    def write(self, text: str) -> int:
        if self.open and text and not text.startswith('\r'):
            self.stream.write('\n')
        if text:
            self.open = text.startswith('\r') and not text.endswith('\n')
        return self.stream.write(text)

    def __getattr__(self, name: str) -> Any:
        return getattr(self.stream, name)
