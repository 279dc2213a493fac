"""Fast DDS shared-memory files in /dev/shm: which exist, which a live process uses, and
removing the ones nobody uses.

Fast DDS gives every participant a segment (``fastrtps_<16 hex>``) and every port it
listens on a port segment (``fastrtps_port<N>``), each with lock files and a named
semaphore (``sem.fastrtps_port<N>_mutex``). A clean exit removes them; a process killed by
SIGKILL, or one that crashes, leaves them behind. ``fastdds shm clean`` removes the
segments whose lock file is free, but not port segments left without a lock file, which a
dead sender keeps. Here a file is a zombie when no process maps it or holds it open (a
port's semaphore: when its port segment is a zombie), which covers both; only files of our
own user are considered (we cannot see other users' processes, and could not remove their
files).
"""

from __future__ import annotations

import os
from pathlib import Path

SHM_DIR = Path('/dev/shm')
MARKS = ('fastrtps_', 'fastdds_')


def fastdds_files(shm_dir: Path = SHM_DIR) -> set[str]:
    """Names of the Fast DDS files in ``shm_dir``."""
    try:
        return {n for n in os.listdir(shm_dir) if any(m in n for m in MARKS)}
    except FileNotFoundError:
        return set()


def files_in_use(shm_dir: Path = SHM_DIR) -> set[str]:
    """Names of the files in ``shm_dir`` that a visible process maps or holds open."""
    prefix = str(shm_dir).rstrip('/') + '/'
    used: set[str] = set()
    for proc in Path('/proc').iterdir():
        if not proc.name.isdigit():
            continue
        try:
            maps = (proc / 'maps').read_text(errors='replace').splitlines()
            fds = list((proc / 'fd').iterdir())
        except OSError:
            continue                # gone meanwhile, or not ours to read
        for line in maps:
            at = line.find(prefix)
            if at >= 0:
                used.add(line[at + len(prefix):].split(' (deleted)')[0])
        for fd in fds:
            try:
                target = os.readlink(fd)
            except OSError:
                continue            # closed meanwhile
            if target.startswith(prefix):
                used.add(target[len(prefix):])
    return used


def zombies(among: set[str] | None = None, shm_dir: Path = SHM_DIR) -> set[str]:
    """Our user's Fast DDS files (of ``among``, default all) that no live process uses."""
    uid = os.getuid()
    candidates = set()
    for name in fastdds_files(shm_dir) if among is None else among:
        try:
            if (shm_dir / name).stat().st_uid == uid:
                candidates.add(name)
        except OSError:
            continue
    used = files_in_use(shm_dir)
    # A port's semaphore is opened only while it is locked, so it is in use whenever its
    # port segment is (sem.fastrtps_port<N>_mutex belongs to fastrtps_port<N>).
    used |= {f'sem.{name}_mutex' for name in used}
    return candidates - used


def remove_zombies(among: set[str] | None = None, shm_dir: Path = SHM_DIR) -> list[str]:
    """Remove our user's Fast DDS files (of ``among``, default all) that no live process
    uses; return their names."""
    removed = []
    for name in sorted(zombies(among, shm_dir)):
        try:
            (shm_dir / name).unlink()
            removed.append(name)
        except OSError:
            continue
    return removed
