"""Mission time paused by an e-stop, resumed where the robot stands (mission_clock.py)."""

from hypothesis import given, strategies as st

from mower_control.paths.mission_clock import MissionClock, resume_time
from mower_control.paths.references import DetourParams, reference_at
from mower_control.paths.trajectory import TrajectoryParams, build_path

S = 1_000_000_000


def test_never_stopped_mission_time_is_the_clock_to_the_nanosecond():
    clock = MissionClock()
    for ns in (0, 1, 10_000_000, 1212 * S + 7):
        assert clock.at(ns) == ns


def test_a_stop_holds_mission_time_and_a_resume_goes_on_from_where_it_is_told():
    clock = MissionClock()
    clock.stop(10 * S)
    assert clock.at(25 * S) == 10 * S and clock.stopped
    clock.resume(30 * S)
    assert clock.at(31 * S) == 11 * S
    clock.stop(40 * S)
    clock.resume(50 * S, mission_ns=21 * S)          # the robot coasted one second on
    assert clock.at(52 * S) == 23 * S and clock.stops == 2


@given(st.lists(st.integers(1, 3 * S), min_size=1, max_size=12))
def test_mission_time_never_runs_ahead_of_the_clock_nor_backwards(gaps):
    clock = MissionClock()
    ns, last = 0, 0
    for gap in gaps:
        ns += gap
        mission = clock.at(ns)
        assert last <= mission <= ns
        last = mission
        if clock.stopped:
            clock.resume(ns)
        else:
            clock.stop(ns)
        assert clock.at(ns) == last                  # an event moves nothing


def test_the_mission_resumes_at_the_path_point_nearest_the_robot_never_behind_where_it_stopped():
    path = build_path(TrajectoryParams(path='detour', detour=DetourParams()))
    r = reference_at(path.segments, path.phases, 13.0)
    assert abs(resume_time(path, 10.0, r.x, r.y, window=10.0) - 13.0) < 0.011
    r = reference_at(path.segments, path.phases, 8.0)       # behind: where it stopped
    assert resume_time(path, 10.0, r.x, r.y, window=10.0) == 10.0
