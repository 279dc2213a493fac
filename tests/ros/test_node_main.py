"""A node process ends with its DDS participant gone before Python exits, and cannot be
killed halfway through that by a second stop request."""

import subprocess
import sys

# A node whose constructor refuses its parameters after it has made a publisher: the
# half-built node is never returned to spin_node, yet its participant must go.
REFUSING = '''
import gc, os, signal
gc.disable()            # no automatic collection: only teardown's own may free the node
before = set(os.listdir('/dev/shm'))
from rclpy.node import Node
from std_msgs.msg import Bool
from mower_msgs_py.nodes.node_main import spin_node

class Refusing(Node):
    def __init__(self):
        super().__init__('refusing_node')
        self.pub = self.create_publisher(Bool, 'refusing', 1)
        self.create_timer(1.0, self.tick)      # a reference cycle, as every node has
        raise ValueError('refusing_node.gain = -1 is out of range')

    def tick(self):
        pass

code = spin_node(Refusing)
mine = sorted(f for f in set(os.listdir('/dev/shm')) - before if 'fastrtps' in f)
print('code', code)
print('files', mine)
print('sigint', signal.getsignal(signal.SIGINT) is signal.SIG_IGN,
      signal.getsignal(signal.SIGTERM) is signal.SIG_IGN)
'''


def test_a_node_refusing_its_parameters_leaves_no_participant_and_ignores_late_signals():
    out = subprocess.run([sys.executable, '-c', REFUSING], capture_output=True, text=True,
                         timeout=60)
    assert out.returncode == 0, out.stderr
    assert '[FATAL] refusing_node.gain = -1 is out of range' in out.stderr
    lines = dict(line.split(' ', 1) for line in out.stdout.splitlines())
    assert lines['code'] == '2'
    assert lines['files'] == '[]'           # the participant is gone before Python exits
    assert lines['sigint'] == 'True True'   # a second stop request cannot interrupt that
