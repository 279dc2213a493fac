"""Every bad input a user can give a command: exit 2, one line on stderr naming it, nothing left.

Each row runs one command with one bad input. It must end with exit code 2 and exactly one
line on stderr that names the input, with no traceback; no node process and no Fast DDS file
may be left behind (the autouse fixture of tests/ros/conftest.py checks both after each row).
"""

import subprocess
import sys

import pytest

SIM = [sys.executable, '-m', 'mower_sim.cli']
LAUNCH = [sys.executable, '-m', 'mower_sim.graph.launcher', '--no-progress']
REPORT = [sys.executable, '-m', 'mower_sim.reports.report_bag']

SYNTAX = 'left_motor_controller:\n  ros__parameters:\n    eso_bandwidth: [60\n'
TYPO = 'left_motor_controler:\n  ros__parameters:\n    eso_bandwidth: 60.0\n'

# (id, command, expected text on the one stderr line); {tmp} is a fresh folder, {syntax} and
# {typo} files holding SYNTAX and TYPO, {dir} an existing folder.
CASES = [
    ('sim_scenario_typo', SIM + ['run', 'circl'], "no scenario 'circl' (did you mean 'circle'?)"),
    ('sim_profile_typo', SIM + ['run', 'circle', '--profile', 'realisable'],
     "(did you mean 'realizable'?)"),
    ('sim_command_typo', SIM + ['runn', 'circle'], "invalid choice: 'runn'"),
    ('sim_out_of_range', SIM + ['run', 'circle', '--set', 'motors.eso_bandwidth=-1'],
     'eso_bandwidth = -1.0: below the allowed range'),
    ('sim_key_typo', SIM + ['run', 'circle', '--set', 'left_motor_controller.eso_bandwith=40'],
     "unknown parameter eso_bandwith (did you mean 'eso_bandwidth'?)"),
    ('sim_nodeless_key', SIM + ['run', 'circle', '--set', 'eso_bandwith=40'],
     "no node declares 'eso_bandwith'"),
    ('sim_set_without_value', SIM + ['run', 'circle', '--set', 'motors.eso_bandwidth'],
     'expected node.key=value'),
    ('sim_missing_file', SIM + ['run', 'circle', '--params', '{tmp}/none.yaml'],
     'none.yaml: no such parameter file'),
    ('sim_folder_as_file', SIM + ['run', 'circle', '--params', '{dir}'], 'is a folder'),
    ('sim_yaml_syntax', SIM + ['run', 'circle', '--params', '{syntax}'], 'syntax.yaml:4:1: YAML'),
    ('sim_node_typo', SIM + ['run', 'circle', '--params', '{typo}'],
     "unknown node 'left_motor_controler' (did you mean 'left_motor_controller'?)"),
    ('sim_wrong_type', SIM + ['run', 'circle', '--set', 'motors.control_law=3'],
     'control_law = 3'),
    ('sim_overshoot', SIM + ['fit-damping', '--overshoot', '90'], 'overshoot: 90.0 %'),
    ('sim_grid', SIM + ['sweep', 'circle', '--grid', 'motors.eso_bandwidth'],
     "--grid 'motors.eso_bandwidth': expected node.param=v1,v2"),
    ('launch_duration', LAUNCH + ['--duration', '-3'], '--duration -3.0: must be >= 0'),
    ('launch_namespace', LAUNCH + ['--namespace', 'bad ns'], "--namespace 'bad ns'"),
    ('launch_domain', LAUNCH + ['--domain-id', '233'], '--domain-id 233: must be 0 ... 232'),
    ('launch_record_exists', LAUNCH + ['--record', '{dir}'], 'exists already'),
    ('launch_json_folder', LAUNCH + ['--json', '{tmp}/no/such/out.json'],
     'argument --json: cannot write {tmp}/no/such/out.json: no directory {tmp}/no/such'),
    ('launch_layout', LAUNCH + ['--layout', 'everything'], "invalid choice: 'everything'"),
    ('launch_scenario_typo', LAUNCH + ['--scenario', 'detuor'],
     "no scenario 'detuor' (did you mean 'detour'?)"),
    ('launch_speed_loop', LAUNCH + ['--scenario', 'motor_step'], 'is a speed-loop scenario'),
    ('launch_yaml_syntax', LAUNCH + ['--params', '{syntax}'], 'syntax.yaml:4:1: YAML'),
    ('launch_bad_value', LAUNCH + ['--set', 'motors.control_law=XYZ'],
     "control_law = 'XYZ': must be one of"),
    ('launch_driver', LAUNCH + ['--driver', 'x:Y'], '--driver needs --no-plant'),
    ('report_missing_bag', REPORT + ['{tmp}/no_bag'], 'no_bag'),
    ('report_not_a_bag', REPORT + ['{dir}'], 'not a rosbag2 bag'),
]


@pytest.mark.parametrize('case', CASES, ids=[c[0] for c in CASES])
def test_a_bad_input_is_one_line_naming_it_and_exit_2(case, tmp_path):
    _, command, expected = case
    folder = tmp_path / 'folder'
    folder.mkdir()
    (tmp_path / 'syntax.yaml').write_text(SYNTAX)
    (tmp_path / 'typo.yaml').write_text(TYPO)
    fill = {'tmp': str(tmp_path), 'dir': str(folder), 'syntax': str(tmp_path / 'syntax.yaml'),
            'typo': str(tmp_path / 'typo.yaml')}
    argv = [a.format(**fill) for a in command]
    proc = subprocess.run(argv, capture_output=True, text=True, timeout=120, cwd=tmp_path)
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2, proc.stderr
    assert len(lines) == 1, proc.stderr
    assert 'Traceback' not in proc.stderr
    assert expected.format(**fill) in lines[0], lines[0]


@pytest.mark.parametrize('process, args', [
    ('left_motor_controller', ['-r', '__node:=left_motor_controller']),
    ('mower_graph', [])])       # the composed process starts and ends as a node does
def test_a_node_given_a_file_rcl_cannot_parse_exits_2_without_a_traceback(process, args,
                                                                          tmp_path):
    # rcl logs its own "[ERROR] ... Failed to parse global arguments" first; the node adds
    # one FATAL line with rcl's reason and exits 2 after a clean shutdown.
    from node_harness import executable
    bad = tmp_path / 'syntax.yaml'
    bad.write_text(SYNTAX)
    proc = subprocess.run([executable(process), '--ros-args', *args, '--params-file', str(bad)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2, proc.stderr
    assert 'Traceback' not in proc.stderr
    fatal = [line for line in proc.stderr.splitlines() if line.startswith('[FATAL]')]
    assert len(fatal) == 1 and "Couldn't parse params file" in fatal[0], proc.stderr
