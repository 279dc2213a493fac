"""The suite's one bag reader (mower_msgs_py/bags.py) and an external plan's file
(mower_msgs_py/plan_files.py): what they read, and a refusal that names the file."""

import numpy as np
import pytest

from mower_msgs_py.bags import TYPESTORE, message_counts, read_messages
from mower_msgs_py.errors import InputFileError
from mower_msgs_py.plan_files import read_plan_file
from mower_sim.records.bag import BagWriter, bag_qos

PATH = 'nav_msgs/msg/Path'


def path_msg(points, frame='odom'):
    types = TYPESTORE.types
    header = types['std_msgs/msg/Header'](
        stamp=types['builtin_interfaces/msg/Time'](sec=0, nanosec=0), frame_id=frame)
    poses = [types['geometry_msgs/msg/PoseStamped'](
        header=header, pose=types['geometry_msgs/msg/Pose'](
            position=types['geometry_msgs/msg/Point'](x=float(x), y=float(y), z=0.0),
            orientation=types['geometry_msgs/msg/Quaternion'](x=0.0, y=0.0, z=0.0, w=1.0)))
        for x, y in points]
    return TYPESTORE.serialize_cdr(types[PATH](header=header, poses=poses), PATH)


def a_bag(folder, messages):
    """A bag of ``(topic, log time [ns], serialised Path)``."""
    bag = BagWriter(folder)
    for topic in sorted({m[0] for m in messages}):
        bag.add_topic(topic, PATH, bag_qos(True, True, False, 1))
    for topic, t, data in messages:
        bag.write(topic, t, data)
    bag.close()
    return folder


def test_the_reader_gives_the_wanted_topics_decoded_in_time_order(tmp_path):
    bag = a_bag(tmp_path / 'b', [('/mow_path', 2, path_msg([(5, 5), (6, 6)])),
                                 ('/plan', 1, path_msg([(0, 0), (1, 0)])),
                                 ('/plan', 3, path_msg([(0, 0), (2, 0)]))])
    assert message_counts(bag) == {'/mow_path': 1, '/plan': 2}
    got = [(topic, t, [p.pose.position.x for p in msg.poses])
           for topic, t, msg in read_messages(bag, lambda topic, kind: True)]
    assert got == [('/plan', 1, [0.0, 1.0]), ('/mow_path', 2, [5.0, 6.0]),
                   ('/plan', 3, [0.0, 2.0])]
    assert [t for _, t, _ in read_messages(bag, lambda topic, kind: topic == '/plan')] == [1, 3]


def test_a_plan_in_a_bag_is_the_last_one_on_plan_else_the_last_path(tmp_path):
    both = a_bag(tmp_path / 'both', [('/plan', 1, path_msg([(0, 0), (1, 0)])),
                                     ('/mow_path', 2, path_msg([(5, 5), (6, 6)]))])
    np.testing.assert_array_equal(read_plan_file(str(both)), [[0.0, 0.0], [1.0, 0.0]])
    driven = a_bag(tmp_path / 'driven', [('/robot/mow_path', 2, path_msg([(5, 5), (6, 6)]))])
    np.testing.assert_array_equal(read_plan_file(str(driven)), [[5.0, 5.0], [6.0, 6.0]])
    elsewhere = a_bag(tmp_path / 'map', [('/plan', 1, path_msg([(0, 0), (1, 0)], 'map'))])
    with pytest.raises(InputFileError, match=r"plan.file = .*frame 'map', not odom"):
        read_plan_file(str(elsewhere))


def test_a_yaml_plan_is_read_in_each_of_its_forms(tmp_path):
    plan = tmp_path / 'plan.yaml'
    plan.write_text('poses:\n  - [0, 0]\n  - [1.5, 0, 0.3]\n  - {x: 2, y: 1}\n')
    np.testing.assert_array_equal(read_plan_file(str(plan)), [[0, 0], [1.5, 0], [2, 1]])


@pytest.mark.parametrize('text, says', [
    ('[[0, 0], [1]]', 'pose 1 is [1]'),
    ('{stripes: []}', 'expected a list of poses'),
    ('[[0, 0], [a, 1]]', 'not a number'),
    ('[[0, 0], [1, 0]', 'not YAML'),
])
def test_a_bad_plan_file_is_refused_naming_the_file_and_what_is_wrong(tmp_path, text, says):
    plan = tmp_path / 'plan.yaml'
    plan.write_text(text)
    with pytest.raises(InputFileError, match='plan.file = ') as err:
        read_plan_file(str(plan))
    assert says in str(err.value)


def test_what_is_not_a_bag_is_refused_naming_it(tmp_path):
    with pytest.raises(InputFileError, match='no such bag folder'):
        list(read_messages(tmp_path / 'none', lambda topic, kind: True))
    (tmp_path / 'empty').mkdir()
    with pytest.raises(InputFileError, match='not a rosbag2 bag'):
        message_counts(tmp_path / 'empty')
    broken = tmp_path / 'broken'
    broken.mkdir()
    (broken / 'metadata.yaml').write_text('rosbag2_bagfile_information: {version: 9}\n')
    with pytest.raises(InputFileError, match='cannot be read as a rosbag2 bag'):
        list(read_messages(broken, lambda topic, kind: True))
    with pytest.raises(InputFileError, match=r'plan.file = .*not a rosbag2 bag'):
        read_plan_file(str(tmp_path / 'empty'))
