"""Mutation testing of the control laws with mutmut (not part of the suite or CI: ~20 min).

    .venv/bin/pip install mutmut==3.8.1        # once; not a requirement of the product
    .venv/bin/python tests/mutation/mutmut_laws.py [--max-children N] [--keep DIR]

mutmut 3 expects a package at ``src/<package>``; ``mower_control`` lives one level deeper
(``src/mower_control/mower_control``, a colcon package), so this script stages a copy: the
package as ``src/mower_control``, ``tests/core``, the suite's ``conftest.py`` and
``oracles.py``, with a ``setup.cfg`` that mutates only the law modules below and runs the core
tests. numba's compiled functions cannot call mutmut's trampolines, so the run sets
``NUMBA_DISABLE_JIT=1`` and the copy drops the ``@kernel`` marks (mutmut skips decorated
functions) and tests/core/test_kernel_paths.py (compiled against interpreted, which needs the
compiler; the suite runs it).

It prints mutmut's results and the score: killed / (killed + survived + timeout). The
surviving mutants and why each is equivalent are in docs/testing.md.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PACKAGE = ROOT / 'src' / 'mower_control' / 'mower_control'

# The law modules: reaching laws, ESO, speed controller, setpoint filter, differentiator,
# heading, kinematic controller, wheel mapping.
LAW_MODULES = ('reaching_laws', 'eso', 'speed_controller', 'setpoint_filter',
               'differentiator', 'heading', 'kinematic_controller', 'wheel_mapping')


def stage(where: Path) -> None:
    """Lay out the copy mutmut runs in."""
    shutil.copytree(PACKAGE, where / 'src' / 'mower_control',
                    ignore=shutil.ignore_patterns('__pycache__'))
    shutil.copytree(ROOT / 'tests' / 'core', where / 'tests' / 'core',
                    ignore=shutil.ignore_patterns('__pycache__'))
    # Compiled against interpreted means nothing without the compiler (and says so).
    (where / 'tests' / 'core' / 'test_kernel_paths.py').unlink()
    for helper in ('conftest.py', 'oracles.py'):
        shutil.copy2(ROOT / 'tests' / helper, where / 'tests' / helper)
    # mutmut leaves decorated functions alone; ``@kernel`` only registers a function for
    # numba (mower_control/_jit.py), which this run does not use, so the copy drops it.
    for module in LAW_MODULES:
        path = where / 'src' / 'mower_control' / 'laws' / f'{module}.py'
        path.write_text(re.sub(r'^@kernel\n', '', path.read_text(), flags=re.M))
    only = '\n'.join(f'    src/mower_control/laws/{m}.py' for m in LAW_MODULES)
    (where / 'setup.cfg').write_text(
        '[mutmut]\n'
        'source_paths = src/mower_control\n'
        f'only_mutate =\n{only}\n'
        'pytest_add_cli_args_test_selection = tests/core\n'
        'pytest_add_cli_args = -p no:cacheprovider -q\n'
        'use_git_change_detection = false\n')
    (where / 'pytest.ini').write_text('[pytest]\ntestpaths = tests\n')


def score(results: str) -> tuple[int, int, list[str]]:
    """(killed, total that count, the surviving mutants' names) from ``mutmut results --all``."""
    killed = total = 0
    survivors = []
    for line in results.splitlines():
        m = re.match(r'\s*(\S+): (\w[\w ]*)$', line)
        if not m:
            continue
        name, status = m.group(1), m.group(2).strip()
        if status in ('killed', 'timeout', 'segfault'):
            killed += 1
            total += 1
        elif status == 'survived':
            total += 1
            survivors.append(name)
    return killed, total, survivors


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--max-children', type=int, default=os.cpu_count() or 1)
    parser.add_argument('--keep', type=Path, help='stage here and keep it (to inspect a mutant)')
    args = parser.parse_args()
    import importlib.util
    if importlib.util.find_spec('mutmut') is None:
        print(f'mutmut is not installed: {sys.executable} -m pip install mutmut==3.8.1',
              file=sys.stderr)
        return 2
    where = args.keep or Path(tempfile.mkdtemp(prefix='mower-mutmut-'))
    if not (where / 'setup.cfg').exists():
        stage(where)
    env = dict(os.environ, NUMBA_DISABLE_JIT='1')
    mutmut = [sys.executable, '-m', 'mutmut']
    subprocess.run(mutmut + ['run', f'--max-children={args.max_children}'], cwd=where, env=env,
                   check=False)
    results = subprocess.run(mutmut + ['results', '--all', 'true'], cwd=where, env=env,
                             capture_output=True, text=True, check=False).stdout
    killed, total, survivors = score(results)
    print('\n'.join(survivors))
    print(f'mutmut on {len(LAW_MODULES)} law modules: {killed} of {total} killed '
          f'({100.0 * killed / max(total, 1):.1f} %), {len(survivors)} survived; '
          f'staged in {where}')
    if not args.keep:
        print(f'(inspect one with: cd {where} && {sys.executable} -m mutmut show <name>)')
    return 0


if __name__ == '__main__':
    sys.exit(main())
