"""How the launcher stops a node process, and what it reports when a stop is not clean.

A process that needs SIGKILL, or dies by a signal, skips its DDS cleanup and leaves shared
memory in /dev/shm, so the launcher must name it (``Child.wait``).
"""

import signal
import sys
import time

import pytest

from mower_sim.config.layouts import NodeSpec
from mower_sim.graph.processes import Child

SPEC = NodeSpec('probe_node', 'mower_sim', 'probe')
READY = 'import signal, sys, time, os\nprint("ready", flush=True)\n'
BEHAVIOUR = {
    # SIGINT ends it with code 0, as every mower node does
    'clean': 'signal.signal(signal.SIGINT, lambda *a: sys.exit(0))\ntime.sleep(60)',
    # ignores SIGINT, so the launcher must escalate (SIGTERM ends it)
    'deaf': 'signal.signal(signal.SIGINT, signal.SIG_IGN)\ntime.sleep(60)',
    # ignores SIGINT and SIGTERM: only SIGKILL ends it
    'stuck': 'signal.signal(signal.SIGINT, signal.SIG_IGN)\n'
             'signal.signal(signal.SIGTERM, signal.SIG_IGN)\ntime.sleep(60)',
    # Python's own SIGINT handling: a node stopped while it is still importing
    'starting': 'time.sleep(60)',
    # crashes while stopping
    'crash': 'signal.signal(signal.SIGINT, lambda *a: os.abort())\ntime.sleep(60)',
}


def start(tmp_path, kind):
    child = Child(SPEC, [sys.executable, '-c', READY + BEHAVIOUR[kind]], {}, tmp_path)
    deadline = time.monotonic() + 20.0
    while 'ready' not in child.log_path.read_text() and time.monotonic() < deadline:
        time.sleep(0.02)            # its handlers are installed once it says ready
    return child


@pytest.mark.parametrize('kind, problem, code', [
    ('clean', None, 0),
    ('starting', None, -signal.SIGINT),
    ('deaf', 'did not stop after SIGINT', -signal.SIGTERM),
    ('stuck', 'did not stop after SIGINT, nor 3 s after SIGTERM; killed', -signal.SIGKILL),
    ('crash', f'died by signal {int(signal.SIGABRT)} while stopping', -signal.SIGABRT),
])
def test_a_stop_that_is_not_clean_is_reported(tmp_path, kind, problem, code):
    child = start(tmp_path, kind)
    child.stop()
    # The time given to stop after SIGINT: one that does stop gets time enough on a busy
    # machine (Python's own exit took over 1 s beside another test); one that ignores SIGINT
    # is escalated after 1 s.
    grace = 1.0 if kind in ('deaf', 'stuck') else 15.0
    assert child.wait(time.monotonic() + grace) == problem
    assert child.proc.returncode == code


def test_a_node_that_had_already_ended_is_not_reported_again(tmp_path):
    child = Child(SPEC, [sys.executable, '-c', 'import sys; sys.exit(1)'], {}, tmp_path)
    child.proc.wait(20.0)
    child.stop()                    # its end was reported when it happened (check_children)
    assert child.wait(time.monotonic() + 1.0) is None
