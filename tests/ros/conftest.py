"""After every ROS test: no node process of ours is left and no Fast DDS segment in /dev/shm.

Both are what an unclean exit leaves behind (a process killed by SIGKILL keeps its shared
memory segments), so a test that leaves either fails here. Only this test run's are counted:
its processes carry its ``MOWER_TEST_RUN`` mark, and a segment counts if it appeared during the
test and no live process uses it (another checkout's running graph makes and uses its own;
one of ours still held by a leftover process is that process's failure).
"""

import os
import time
from pathlib import Path

import pytest

from mower_sim.graph.shm import fastdds_files as dds_segments
from mower_sim.graph.shm import zombies

OURS = ('lib/mower_control/', 'lib/mower_sim/', 'mower_sim.graph.launcher', 'mower-launch')


def our_processes() -> dict[int, str]:
    """Node and launcher processes of this test run (they carry its ``MOWER_TEST_RUN``)."""
    found = {}
    me = os.getpid()
    mark = f'MOWER_TEST_RUN={os.environ["MOWER_TEST_RUN"]}'.encode()
    for entry in Path('/proc').iterdir():
        if not entry.name.isdigit() or int(entry.name) == me:
            continue
        try:
            args = (entry / 'cmdline').read_bytes().decode(errors='replace').split('\0')
            if mark not in (entry / 'environ').read_bytes().split(b'\0'):
                continue                    # another run's, or no test's at all
        except OSError:
            continue
        if any(a.endswith('pytest') for a in args[:3]):
            continue                        # a test runner, not a node
        cmd = ' '.join(args)
        if any(mark in cmd for mark in OURS):
            found[int(entry.name)] = cmd
    return found


@pytest.fixture(autouse=True)
def leaves_nothing_behind():
    before_procs, before_shm = set(our_processes()), dds_segments()
    yield
    deadline = time.monotonic() + 10.0
    while True:
        procs = {p: c for p, c in our_processes().items() if p not in before_procs}
        shm = dds_segments() - before_shm
        if shm and not procs:
            shm = zombies(among=shm)        # not the live ones: another run's, in use
        if not procs and not shm:
            return
        if time.monotonic() > deadline:
            break
        time.sleep(0.2)
    assert not procs, f'node processes left running: {procs}'
    assert not shm, f'Fast DDS segments left in /dev/shm: {sorted(shm)}'


@pytest.fixture(scope='module')
def offline_circle():
    """The offline run of the circle (DURATION s) the graph runs are compared with."""
    from mower_sim.config.files import load_config
    from mower_sim.offline.scenarios import run_scenario
    from helpers import DURATION
    cfg = load_config('circle', 'realizable', sets=[f'mower_sim.duration={DURATION}'])
    return run_scenario('circle', 'realizable', cfg)
