"""The project reads a parameter file exactly as rcl does: a real node is given the same file.

The node (a plain rclpy node in its own process, every parameter of the file declared from its
overrides) reports the type and value rcl gave each scalar; the project's loader
(mower_sim/config/param_yaml.py) must give the same for every entry of the table of
tests/param_table.py.
"""

import json
import subprocess
import sys

from param_table import SCALARS, same

from mower_sim.config import param_yaml

NODE = '''
import json, math, sys
import rclpy
from rclpy.node import Node
rclpy.init(args=['--ros-args', '--params-file', sys.argv[1]])
node = Node('reader', automatically_declare_parameters_from_overrides=True)
out = {}
for name, p in node.get_parameters_by_prefix('').items():
    v = p.value
    if isinstance(v, float) and not math.isfinite(v):
        v = repr(v)
    out[name] = [type(p.value).__name__, v]
node.destroy_node()
rclpy.shutdown()
print(json.dumps(out))
'''


def test_a_node_reads_every_scalar_of_the_table_as_the_project_does(tmp_path):
    keys = {f'p{i}': text for i, text in enumerate(sorted(SCALARS))}
    body = ''.join(f'    {key}: {text}\n' for key, text in keys.items())
    path = tmp_path / 'scalars.yaml'
    path.write_text(f'/**:\n  ros__parameters:\n{body}')
    proc = subprocess.run([sys.executable, '-c', NODE, str(path)], capture_output=True,
                          text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    by_rcl = json.loads(proc.stdout.strip().splitlines()[-1])
    ours = param_yaml.load(path.read_text(), str(path))['/**']['ros__parameters']
    for key, text in keys.items():
        kind, value = by_rcl[key]
        if kind == 'float' and isinstance(value, str):
            value = float(value)                     # inf, -inf, nan (JSON has none)
        rcl = {'float': float, 'int': int, 'bool': bool, 'str': str}[kind](value)
        assert same(ours[key], rcl), f'{text!r}: rcl reads {rcl!r}, the project {ours[key]!r}'
