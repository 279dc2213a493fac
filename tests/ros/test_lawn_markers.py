"""The trajectory publisher of a lawn offers RViz and Foxglove the lawn, its keep-out zones and
the plan as a latched visualization_msgs/MarkerArray on lawn_markers; a bad lawn stops it with
exit 2 naming the problem."""

import subprocess

from visualization_msgs.msg import MarkerArray

from mower_msgs_py import topics
from mower_msgs_py.nodes.qos import profile

from node_harness import Probe, executable, params_file, start_node, stop_node


def test_a_late_subscriber_gets_the_lawn_markers(tmp_path):
    proc, out = start_node('trajectory_publisher', params_file(tmp_path, scenario='lawn'))
    probe = Probe()
    got = []
    try:
        out.wait_for('lawn: ', 60)
        # Subscribed after the node published: transient local hands it over.
        probe.node.create_subscription(MarkerArray, topics.LAWN_MARKERS, got.append,
                                       profile(topics.LAWN_MARKERS))
        probe.spin_until(lambda: got, timeout=30)
    finally:
        probe.close()
        assert stop_node(proc) == 0, out.text
    markers = got[0].markers
    names = [m.ns for m in markers]
    assert names.count('keep_outs') == 2 and names.count('inflated_keep_outs') == 2
    assert {'lawn', 'plan', 'free_space'} <= set(names)
    lawn = next(m for m in markers if m.ns == 'lawn')
    assert lawn.header.frame_id == 'odom' and lawn.type == lawn.LINE_STRIP
    assert [(p.x, p.y) for p in lawn.points][:6] == [(0, 0), (10, 0), (10, 4), (5, 4), (5, 8),
                                                     (0, 8)]
    plan = next(m for m in markers if m.ns == 'plan')
    assert len(plan.points) > 1000


def test_a_bad_lawn_stops_the_node_with_exit_2_naming_the_problem(tmp_path):
    params = params_file(tmp_path, scenario='lawn',
                         node_sets={'trajectory_publisher': {
                             'lawn.keep_outs': '20 20, 21 20, 21 21'}})
    proc = subprocess.run([executable('trajectory_publisher'), '--ros-args', '--params-file',
                           str(params), '-p', 'use_sim_time:=false'],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2
    assert 'lawn.keep_outs zone 1 lies outside the lawn' in proc.stdout + proc.stderr
