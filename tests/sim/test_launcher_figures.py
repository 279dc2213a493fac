"""What the commands say: a run's completeness, the parameters the pacing overrides, the help
of every option (no ROS)."""

from mower_sim.reports.run_metrics import observed_completeness

P = 1_000_000


def traces(motor_steps, tracking_ticks):
    """The counts of samples held of these steps and ticks."""
    return len(motor_steps), len(tracking_ticks)


def test_a_lockstep_run_expects_every_step_and_every_tick_of_its_duration():
    whole = observed_completeness(*traces(range(2000), range(200)), P, 10, duration=2.0)
    assert whole['missing_motor_samples'] == 0 and whole['observed_fraction'] == 1.0
    late = observed_completeness(*traces(range(300, 2000), range(30, 200)), P, 10, 2.0)
    assert late['missing_motor_samples'] == 300 and late['missing_tracking_samples'] == 30
    assert late['expected_motor_samples'] == 2000


def test_a_realtime_run_counts_the_states_the_monitor_lost():
    out = observed_completeness(*traces(range(900), range(90)), P, 10, None, lost=100)
    assert out['missing_motor_samples'] == 100 and out['expected_motor_samples'] == 1000
    assert out['missing_tracking_samples'] == 0 and out['observed_fraction'] == 0.9


def test_a_realtime_run_counts_the_encoder_samples_no_controller_answered():
    # 1500 published, 1000 answered (100 of them lost by the monitor): 500 unanswered.
    out = observed_completeness(*traces(range(900), range(90)), P, 10, None, lost=100,
                                published=1500)
    assert out['expected_motor_samples'] == 1500 and out['unanswered_motor_samples'] == 500
    assert out['missing_motor_samples'] == 600 and out['observed_fraction'] == 0.9
    assert out['answered_fraction'] == 1000 / 1500


def test_encoder_samples_are_counted_over_the_answered_stamps_in_constant_memory():
    from mower_sim.records.traces import SampleCounter
    counter = SampleCounter()
    for stamp in range(0, 5000):                # a driver running before the controllers
        counter.add(stamp)
    counter.open(1000)
    for stamp in range(5000, 3 * SampleCounter.EARLY):
        counter.add(stamp)
    last = 3 * SampleCounter.EARLY - 100
    assert counter.within(last) == last - 1000 + 1
    assert len(counter._early) == 0 and len(counter._tail) == SampleCounter.TAIL


def test_every_value_the_pacing_overrides_is_reported_with_its_nodes_and_reason():
    from mower_sim.config.files import load_config
    from mower_sim.config.graph_parameters import node_parameters
    config = load_config('circle', 'realizable')
    overrides: dict[str, list[str]] = {}
    doc = node_parameters(config, 'lockstep', 5.0, overrides=overrides)
    motor = doc['/**/left_motor_controller']['ros__parameters']
    assert motor['feedback_timeout'] == 0.0 and motor['synchronous'] is True
    file_value = config.ros_parameters('left_motor_controller')['feedback_timeout']
    change = f'feedback_timeout: {file_value!r} -> 0.0 (lockstep: the plant is the watchdog)'
    assert overrides[change] == ['left_motor_controller', 'right_motor_controller']
    assert all(key.split(':')[0] in ('synchronous', 'odom_timeout', 'sync_timeout',
                                     'feedback_timeout', 'sensor_timeout')
               for key in overrides)
    realtime: dict[str, list[str]] = {}
    node_parameters(config, 'realtime', 5.0, overrides=realtime)
    assert realtime == {}        # the files are written for realtime: nothing to override


def test_every_option_of_every_command_says_what_it_does():
    import argparse

    from mower_sim import cli

    from mower_sim.graph import launcher

    from mower_sim.reports import report_bag
    from mower_sim.nodes import mower_graph

    def parsers(parser):
        yield parser
        for action in parser._actions:
            if isinstance(action, argparse._SubParsersAction):
                for sub in action.choices.values():
                    yield from parsers(sub)
    for top in (cli.build_parser(), launcher.build_parser(), report_bag.build_parser(),
                mower_graph._parser()):
        for parser in parsers(top):
            for action in parser._actions:
                if isinstance(action, (argparse._HelpAction, argparse._SubParsersAction)):
                    continue
                name = '/'.join(action.option_strings) or action.dest
                assert action.help, f'{parser.prog} {name}'


def test_namespaces_are_checked_by_the_rules_of_ros():
    from mower_sim.config.layouts import namespace_problem
    for good in ('', '/', 'robot_1', '/fleet/robot_1', 'fleet/robot_1/'):
        assert namespace_problem(good) is None, good
    for bad in ('bad ns', '1robot', '/fleet//robot', 'robot-1'):
        assert namespace_problem(bad), bad


def test_only_the_newest_run_folders_are_kept_but_never_a_running_launchers(tmp_path):
    import os
    import time
    from mower_sim.graph.command_line import prune_runs
    running = os.getppid()                            # a process that is alive
    names = [f'mower-launch-2026-12-21-10-00-0{k}-{pid}-x' for k, pid in
             enumerate((999999991, running, 999999992, 999999993, 999999994))]
    for k, name in enumerate(names):
        (tmp_path / name).mkdir()
        os.utime(tmp_path / name, (time.time() - 100 + k, time.time() - 100 + k))
    removed = prune_runs(tmp_path, keep=2)
    assert [p.name for p in removed] == [names[0], names[2]]
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([names[1], names[3], names[4]])
