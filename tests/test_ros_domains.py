"""The test run's block of ROS domains (tests/ros_domains.py): never one in use."""

import fcntl
import os

import pytest

import ros_domains as rd


def port(domain, offset=10):
    return rd.PORT_BASE + rd.DOMAIN_GAIN * domain + offset


def test_a_block_with_a_bound_port_of_any_of_its_domains_is_passed_over(tmp_path):
    # Domain 7 (the second block, 5 ... 8) has a participant: its user unicast port.
    base, lock = rd.reserve(4, 5, tmp_path, ports={port(7, 11), 80})
    assert base == 9
    lock.close()


def test_a_block_another_run_holds_is_passed_over_and_free_again_when_it_ends(tmp_path):
    first, held = rd.reserve(4, 5, tmp_path, ports=set())
    second, other = rd.reserve(4, 5, tmp_path, ports=set())
    assert (first, second) == (5, 9)
    other.close()
    held.close()                                  # the run ended: its lock went with it
    again, lock = rd.reserve(4, 5, tmp_path, ports=set())
    assert again == 5
    lock.close()


def test_the_search_wraps_round_to_domain_one(tmp_path):
    last = rd.MAX_DOMAIN_ID - 3
    busy = {port(d) for d in range(last - 8, rd.MAX_DOMAIN_ID + 1)}
    base, lock = rd.reserve(4, last, tmp_path, ports=busy)
    assert base == 1
    lock.close()


def test_every_block_taken_is_an_error_not_a_shared_domain(tmp_path):
    busy = {port(d) for d in range(0, rd.MAX_DOMAIN_ID + 1)}
    with pytest.raises(OSError, match='every block of 4 ROS domains is in use'):
        rd.reserve(4, 1, tmp_path, ports=busy)


def test_this_run_holds_its_own_block():
    # The run's conftest reserved its block (in the xdist controller, whose environment the
    # workers inherit): its lock file is taken. A domain the user set has no lock.
    held = os.environ.get('MOWER_TEST_DOMAIN_LOCK')
    base = int(os.environ['MOWER_TEST_DOMAIN'])
    assert 0 <= base <= rd.MAX_DOMAIN_ID - 3
    if held is not None:
        assert held == str(rd.LOCK_DIR / f'{base}-4.lock')
        with open(held, 'a') as f, pytest.raises(BlockingIOError):
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)


def test_the_ports_of_a_live_participant_are_seen_as_its_domain():
    ports = rd.bound_udp_ports()
    assert all(isinstance(p, int) and 0 <= p < 65536 for p in ports)
    assert rd.domain_of_port(port(37, 11)) == 37 and rd.domain_of_port(7399) is None
