"""A block of ROS domains no other process on this machine uses, held for one test run.

Two test runs in one domain see each other's messages: a lockstep graph then follows the other
run's samples and its traces differ from the offline simulator's in the sixth digit. Another
checkout of this project, a benchmark or a user's robot may run beside the suite, and a domain
id drawn from the process id alone meets theirs now and then. So a block is taken only when

- no process has a UDP port of any of its domains bound (Fast DDS binds its participants'
  unicast ports at 7400 + 250 * domain + 10 ... 249: RTPS's default port mapping), and
- no other test run holds its lock file (two runs starting at the same moment, before either
  has a participant).

The lock is an ``flock`` held by the returned file object: it goes with the process, even one
killed by SIGKILL, so a crashed run leaves nothing to clean up.
"""

from __future__ import annotations

import fcntl
import os
import tempfile
from pathlib import Path
from typing import IO

PORT_BASE = 7400            # RTPS port mapping: PB + DG * domain (+ offsets under DG)
DOMAIN_GAIN = 250
MAX_DOMAIN_ID = 232         # the last domain whose ports fit under 65536
LOCK_DIR = Path(tempfile.gettempdir()) / 'mower-test-domains'


def bound_udp_ports() -> set[int]:
    """The local UDP ports bound on this machine (IPv4 and IPv6)."""
    ports = set()
    for table in ('/proc/net/udp', '/proc/net/udp6'):
        try:
            lines = Path(table).read_text().splitlines()[1:]
        except OSError:
            continue
        for line in lines:
            local = line.split()[1]                       # address:port, in hex
            ports.add(int(local.rsplit(':', 1)[1], 16))
    return ports


def domain_of_port(port: int) -> int | None:
    """The domain whose RTPS port range holds ``port`` (None: below the first)."""
    return None if port < PORT_BASE else (port - PORT_BASE) // DOMAIN_GAIN


def reserve(width: int, start: int, lock_dir: Path = LOCK_DIR,
            ports: set[int] | None = None) -> tuple[int, IO[str]]:
    """The first block of ``width`` free domains at or after ``start`` (wrapping round, from
    domain 1), and the open lock file that holds it; ``OSError`` when every block is taken."""
    used = {domain_of_port(p) for p in (bound_udp_ports() if ports is None else ports)}
    lock_dir.mkdir(parents=True, exist_ok=True)
    bases = list(range(1, MAX_DOMAIN_ID - width + 2, width))
    first = next((i for i, b in enumerate(bases) if b >= start), 0)
    for base in bases[first:] + bases[:first]:
        if any(d in used for d in range(base, base + width)):
            continue
        lock = open(lock_dir / f'{base}-{width}.lock', 'w')
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            lock.close()
            continue
        lock.write(f'{os.getpid()}\n')
        lock.flush()
        return base, lock
    raise OSError(f'every block of {width} ROS domains is in use on this machine')
