"""Bad input at the command line: exit 2, one line naming it, no traceback, nothing left.

(The ROS tests' fixture checks that no node process and no Fast DDS segment is left.)
"""

import sys

import pytest

from node_harness import run

HUGE = '9' * 100_000
LAUNCH = ['-m', 'mower_sim.graph.launcher', '--no-progress']
SIM = ['-m', 'mower_sim.cli', 'run', 'circle']


def one_line_refusal(done, *needles):
    assert done.returncode == 2, done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and len(lines[0]) < 300, done.stderr[:2000]
    assert 'Traceback' not in done.stderr
    for needle in needles:
        assert needle in lines[0]


@pytest.mark.parametrize('tool', [SIM, LAUNCH], ids=['mower-sim', 'mower-launch'])
def test_a_set_value_of_a_hundred_thousand_digits(tool, tmp_path):
    done = run([*tool, '--set', f'motors.eso_bandwidth={HUGE}'], timeout=120, cwd=tmp_path)
    one_line_refusal(done, 'motors.eso_bandwidth', 'more than 4300 digits')
    assert not list(tmp_path.iterdir())


@pytest.mark.parametrize('tool', [SIM, LAUNCH], ids=['mower-sim', 'mower-launch'])
def test_an_empty_parameter_file(tool, tmp_path):
    empty = tmp_path / 'empty.yaml'
    empty.write_text('# nothing yet\n')
    done = run([*tool, '--params', str(empty)], timeout=120, cwd=tmp_path)
    one_line_refusal(done, str(empty), 'empty')


@pytest.mark.parametrize('command', [
    ['-m', 'mower_sim.reports.report_bag', 'BAG', '--plot', '/nonexistent/fig.png'],
    [*SIM, '--plot', '/nonexistent/fig.png'],
    [*LAUNCH, '--plot', '/nonexistent/fig.png'],
    ['-m', 'mower_sim.calibration.calibrate', 'BAG', '--out', '/nonexistent/model.yaml'],
], ids=['mower-report', 'mower-sim', 'mower-launch', 'mower-calibrate'])
def test_an_output_that_cannot_be_written_is_refused_before_any_work(command, tmp_path):
    command = [str(tmp_path) if c == 'BAG' else c for c in command]
    done = run(command, timeout=120, cwd=tmp_path)
    one_line_refusal(done, 'cannot write /nonexistent/', 'no directory /nonexistent')


@pytest.mark.parametrize('driver, needle', [
    ('no_such_module:Driver', "No module named 'no_such_module'"),
    ('json:NoSuchClass', "has no attribute 'NoSuchClass'"),
    ('json:JSONDecoder', 'is not a rclpy.node.Node subclass'),
    ('nocolon', 'expected MODULE:CLASS'),
])
def test_a_driver_that_cannot_be_hosted_is_refused_before_anything_starts(driver, needle,
                                                                          tmp_path):
    done = run([*LAUNCH, '--no-plant', '--layout', 'wheels', '--driver', driver],
               timeout=60, cwd=tmp_path)
    one_line_refusal(done, '--driver', needle)
    assert not list(tmp_path.iterdir())


def test_an_error_after_the_progress_line_starts_a_line_of_its_own():
    import io
    from mower_sim.graph.command_line import ProgressStream
    from mower_sim.graph.launcher import Launch
    stream = ProgressStream(io.StringIO())
    sys_stderr, sys.stderr = sys.stderr, stream
    try:
        Launch._progress(1.0, 8.0, 1.0)
        print('mower-launch: error: something', file=sys.stderr)
    finally:
        sys.stderr = sys_stderr
    text = stream.stream.getvalue()
    assert text.endswith('real time\nmower-launch: error: something\n')
