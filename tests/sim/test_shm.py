"""Zombie Fast DDS files in /dev/shm: removed when no process uses them, kept otherwise."""

import os
import subprocess
import sys

from mower_sim.graph.shm import SHM_DIR, fastdds_files, files_in_use, remove_zombies


def test_only_files_no_process_maps_or_holds_open_are_removed():
    tag = f'{os.getpid()}_test'
    zombie, held, mapped = (SHM_DIR / f'fastrtps_{tag}_{k}' for k in ('zombie', 'held', 'mapped'))
    for f in (zombie, held, mapped):
        f.write_bytes(b'\0' * 4096)
    # one held open by this process, one mapped (and its descriptor closed) by another
    keeper = subprocess.Popen(
        [sys.executable, '-c', 'import mmap, sys\n'
         f'f = open({str(mapped)!r}, "r+b"); m = mmap.mmap(f.fileno(), 4096); f.close()\n'
         'print("mapped", flush=True); sys.stdin.read()'],
        stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    try:
        assert keeper.stdout.readline().strip() == 'mapped'
        with open(held, 'rb'):
            assert {held.name, mapped.name} <= files_in_use()
            assert zombie.name not in files_in_use()
            removed = remove_zombies(among={zombie.name, held.name, mapped.name})
            assert zombie.name in removed
            assert held.name not in removed and mapped.name not in removed
            assert held.exists() and mapped.exists() and not zombie.exists()
    finally:
        keeper.communicate('')
        for f in (zombie, held, mapped):
            f.unlink(missing_ok=True)
    assert not {zombie.name, held.name, mapped.name} & fastdds_files()
