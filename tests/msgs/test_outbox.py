"""The observer outbox: the control path hands samples over and never waits or fails."""

import pytest

from mower_msgs_py.outbox import Outbox


def test_offered_samples_are_built_and_published_in_order_only_when_flushed():
    sent = []
    box = Outbox(capacity=10)
    for k in range(3):
        box.offer(sent.append, lambda k: f'msg {k}', k)
    assert sent == [] and len(box) == 3          # offer builds and publishes nothing
    assert box.flush(2) == 2 and sent == ['msg 0', 'msg 1']
    box.flush()
    assert sent == ['msg 0', 'msg 1', 'msg 2'] and box.sent == 3 and len(box) == 0


def test_a_full_outbox_drops_the_oldest_sample_and_counts_it():
    sent = []
    box = Outbox(capacity=4)
    for k in range(10):
        box.offer(sent.append, int, k)
    box.flush()
    assert sent == [6, 7, 8, 9]
    assert box.dropped == 6 and box.offered == 10
    assert box.counts() == {'observer_samples_dropped': 6, 'observer_publish_failures': 0}


def test_a_publish_that_raises_is_counted_and_never_reaches_the_caller():
    def refuse(msg):
        raise RuntimeError('Failed to publish: cannot publish data')
    sent = []
    box = Outbox()
    box.offer(refuse, str, 1)
    box.offer(sent.append, str, 2)
    assert box.flush() == 2                      # the failure does not stop the next one
    assert sent == ['2'] and box.failed == 1 and 'cannot publish data' in box.last_error


def test_an_outbox_needs_room_for_one_sample():
    with pytest.raises(ValueError, match='capacity = 0'):
        Outbox(capacity=0)


def test_nodes_sharing_an_outbox_each_count_their_own_drops():
    box = Outbox(capacity=2)
    sent = []
    for owner in ('a', 'a', 'b', 'b', 'b'):      # drops a, a, then b
        box.offer(sent.append, str, owner, owner=owner)
    assert box.counts('a')['observer_samples_dropped'] == 2
    assert box.counts('b')['observer_samples_dropped'] == 1
    assert box.counts()['observer_samples_dropped'] == 3
