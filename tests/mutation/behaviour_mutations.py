"""Each behaviour test catches a broken product: apply a mutation, run the tests that must
catch it, expect them to fail, restore the file (not part of the suite or CI: ~15 min).

    .venv/bin/python tests/mutation/behaviour_mutations.py [NAME ...]

Each mutation is one textual change of one product file (the text must occur exactly once)
and the tests that must fail with it. The script prints one line per mutation: caught (some
listed test failed) or MISSED, and exits 1 if any was missed. The working tree must be clean
for the mutated files; each is restored from its own text afterwards, also on Ctrl-C.
"""

from __future__ import annotations

import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
CONTROL = 'src/mower_control/mower_control/'
SIM = 'src/mower_sim/mower_sim/'


@dataclass(frozen=True)
class Mutation:
    name: str
    what: str
    path: str
    old: str
    new: str
    tests: tuple[str, ...]


MUTATIONS = (
    Mutation('zero_volts', 'a motor controller that always sends 0 V',
             CONTROL + 'nodes/motor_controller.py',
             'convert.voltage_command(v.stamp, self.wheel, v.volts)',
             'convert.voltage_command(v.stamp, self.wheel, 0.0)',
             ('tests/ros/test_realtime.py',
              'tests/ros/test_observers.py::test_with_a_slow_observer_a_realtime_run_goes_on_'
              'and_tracks',
              'tests/ros/test_hardware.py::test_a_driver_class_loaded_by_name_runs_in_the_wheel'
              '_loop_process',
              'tests/ros/test_hardware.py::test_the_controllers_track_the_hardware_emulator_'
              'within_the_stated_band')),
    Mutation('silent_driver', 'a driver that publishes no encoder samples (nothing to answer)',
             SIM + 'nodes/hardware_emulator.py',
             '            self.pub_joints.publish(msg)\n',
             '            pass\n',
             ('tests/ros/test_hardware.py::test_a_driver_class_loaded_by_name_runs_in_the_wheel'
              '_loop_process',)),
    Mutation('refused_answered', 'a refused (backwards) encoder sample is answered',
             CONTROL + 'supervision/motor_supervisor.py',
             '                return [Voltage(stamp, self.last_answer)]   # the driver needs an '
             'answer\n            return []\n',
             '                return [Voltage(stamp, self.last_answer)]   # the driver needs an '
             'answer\n            return [Voltage(stamp, self.last_answer or 0.0)]\n',
             ('tests/ros/test_motor_faults.py::test_a_sample_stamped_backwards_is_refused_and_'
              'not_answered',)),
    Mutation('outbox_never_drops', 'an outbox that never drops (it grows without bound)',
             'src/mower_msgs_py/mower_msgs_py/outbox.py',
             '        if len(self._queue) >= self.capacity:',
             '        if False:',
             ('tests/msgs/test_outbox.py',)),
    Mutation('settle_from_first_sample', 'settle times counted from the first sample',
             SIM + 'offline/metrics.py',
             '    t0 = 0.0 if start is None else start\n',
             '    t0 = float(np.asarray(t)[0]) if start is None else start\n',
             ('tests/core/test_metrics.py',
              'tests/sim/test_tracking.py::test_a_graph_run_whose_first_pose_came_late_scores_as'
              '_the_offline_run')),
    Mutation('coverage_by_chunk', 'the streamed coverage swept chunk by chunk, not in blocks',
             SIM + 'offline/coverage.py',
             '            full = len(rows) // self.BLOCK * self.BLOCK\n',
             '            full = len(rows)\n',
             ('tests/core/test_lawn.py::test_the_coverage_of_a_run_cut_into_any_chunks_is_that'
              '_of_the_whole_run',)),
    Mutation('patch_at_centroid', 'a missed patch located by its centroid',
             SIM + 'offline/coverage.py',
             '        inside = g.representative_point()',
             '        inside = g.centroid',
             ('tests/core/test_lawn.py::test_a_missed_ring_round_a_keep_out_zone_is_located_on_'
              'the_ring',)),
    Mutation('narrow_cut', 'the mowed area swept with half the cutting width',
             SIM + 'offline/coverage.py',
             "    return LineString(xy).buffer(0.5 * cutting_width, cap_style='flat', "
             "quad_segs=4)",
             "    return LineString(xy).buffer(0.25 * cutting_width, cap_style='flat', "
             "quad_segs=4)",
             ('tests/core/test_lawn.py::test_the_covered_fraction_is_that_of_a_grid_counted_'
              'apart',
              'tests/sim/test_lawn_mission.py::test_the_whole_mission_covers_the_lawn_and_keeps'
              '_clear')),
    Mutation('figure_without_mowed', 'the coverage figure does not draw the mowed area',
             SIM + 'reports/scenario_report.py',
             "    _fill(ax, mowed, facecolor='#b8e0a8', edgecolor='none', label='mowed')\n",
             '',
             ('tests/sim/test_lawn_mission.py::test_the_coverage_figure_draws_what_was_mowed_and'
              '_missed',)),
    Mutation('figure_cut_short', 'the observed tracking figure without its last 0.5 s',
             SIM + 'reports/report_bag.py',
             '    plot_tracking_traces(observed_figure_traces(arrays, config), out, title,',
             "    arrays = {k: v[:-50] if k in ('t_kin', 'x_error', 'y_error', 'heading_error', "
             "'desired_heading') else v for k, v in arrays.items()}\n"
             '    plot_tracking_traces(observed_figure_traces(arrays, config), out, title,',
             ('tests/ros/test_figures.py',)),
    Mutation('not_compiled', 'the offline loops not compiled (interpreted, as the nodes run)',
             CONTROL + '_jit.py',
             '    return njit(cache=True, fastmath=FASTMATH, error_model=ERROR_MODEL)(fn)',
             '    return fn',
             ('tests/core/test_kernel_paths.py',)),
    Mutation('estimator_beside_the_loop', 'a robot layout with the pose estimator in a '
             'process of its own',
             SIM + 'config/layouts.py',
             "WHEEL_LOOP = ('sim_plant', 'pose_estimator', 'left_motor_controller', "
             "'right_motor_controller')",
             "WHEEL_LOOP = ('sim_plant', 'left_motor_controller', 'right_motor_controller')",
             ('tests/sim/test_launch_file.py',)),
    Mutation('ready_unwired', "the monitor says ready before the control path is wired",
             SIM + 'nodes/monitor.py',
             'and self.all_matched() and \\\n                not self.unwired():',
             'and self.all_matched():',
             ('tests/ros/test_start_wiring.py',)),
    Mutation('readers_unreported', 'the nodes do not report their control-input readers',
             'src/mower_msgs_py/mower_msgs_py/nodes/transport.py',
             "if topic in topics.CONTROL_INPUTS and 'event_callbacks' not in kwargs:",
             'if False:',
             ('tests/ros/test_start_wiring.py',)),
    Mutation('configured_is_active', 'a managed node active as soon as it is configured',
             'src/mower_msgs_py/mower_msgs_py/nodes/managed.py',
             '        self.configured = True\n        return SUCCESS',
             '        self.configured = self.active = True\n        return SUCCESS',
             ('tests/ros/test_lifecycle.py::test_a_motor_controller_goes_through_its_states_'
              'from_outside',)),
    Mutation('deactivate_silent', 'a deactivated motor controller sends no 0 V',
             CONTROL + 'nodes/motor_controller.py',
             'self.publish(self.supervisor.deactivate(',
             'list(self.supervisor.deactivate(',
             ('tests/ros/test_lifecycle.py::test_a_motor_controller_goes_through_its_states_'
              'from_outside',
              'tests/ros/test_lifecycle.py::test_deactivating_a_motor_controller_in_a_realtime_'
              'run_gives_exactly_0_v')),
    Mutation('failed_transition_ignored', 'the launcher goes on past a failed configure',
             SIM + 'graph/launcher.py',
             "            print(f'mower-launch: node {err}{tail}', file=sys.stderr)\n"
             "            return EXIT_BAD_INPUT",
             '            return 0',
             ('tests/ros/test_lifecycle.py::test_the_launcher_names_a_node_that_fails_its_'
              'configure_and_exits_2',)),
    Mutation('no_driver_wait', 'the controllers activated before the driver is up',
             SIM + 'graph/launcher.py',
             '                wait_for_driver(node, topics.JOINT_STATES, spin)',
             '                pass',
             ('tests/ros/test_lifecycle.py::test_no_controller_is_activated_before_the_driver_'
              'is_up',)),
    Mutation('late_reader_local', 'a composed node configured again waits for direct delivery '
             'of a topic fed from outside', 'src/mower_msgs_py/mower_msgs_py/nodes/transport.py',
             'if self._finalized and name not in self.published:',
             'if False:',
             ('tests/ros/test_lifecycle.py::test_a_motor_controller_composed_with_its_peer_is_'
              'cleaned_up_and_configured_again',)),
    Mutation('lost_response_asked_again', 'a transition whose response was lost asked again, '
             'not read back from ~/get_state', CONTROL + 'nodes/lifecycle_manager.py',
             'response = _call(client, request, spin, deadline, reached)',
             'response = _call(client, request, spin, deadline, None)',
             ('tests/ros/test_lifecycle.py::test_a_lost_transition_response_is_made_up_for_'
              'by_the_state_not_asked_twice',)),
    Mutation('plain_ring_margin', 'the rings kept a fixed 2 L^2 / (24 r) from the edge',
             CONTROL + 'paths/lawn_headland.py',
             'margin = ring_margin(self.free, p, self.radius)',
             'margin = p.transition_length ** 2 / (12.0 * max(self.radius, p.inflation))',
             ('tests/core/test_lawn.py::test_the_rings_keep_no_more_from_the_edge_than_their_'
              'corners_need', 'tests/sim/test_angle_sweep.py')),
    Mutation('headland_all_round', 'the stripes kept the headland from every edge, also '
             'from those they run along', CONTROL + 'paths/lawn.py',
             'region = stripe_region(self.free, self.nav, angle, self.room)',
             'region = rotate(self.region, -angle, origin=(0.0, 0.0), use_radians=True)',
             ('tests/core/test_lawn.py::test_the_stripes_beside_an_edge_they_run_along_meet_'
              'its_rings',)),
    Mutation('lead_turned_by_merge', 'merging a transfer\'s corners could turn its leads',
             CONTROL + 'paths/lawn_routing.py',
             'abs(wrap_to_pi(_heading(cand[0], cand[1]) - first)) > 1e-6 or',
             'False and',
             ('tests/core/test_lawn.py::test_merging_a_transfers_corners_keeps_the_headings_it_'
              'leaves_and_enters_by',)),
)


def run(mutation: Mutation) -> tuple[bool, float, str]:
    """Apply, test, restore; (caught, seconds, the tests' summary and first failure)."""
    path = ROOT / mutation.path
    original = path.read_text()
    if original.count(mutation.old) != 1:
        raise SystemExit(f'{mutation.name}: the text to change occurs '
                         f'{original.count(mutation.old)} times in {mutation.path}')
    start = time.monotonic()
    try:
        path.write_text(original.replace(mutation.old, mutation.new))
        done = subprocess.run([sys.executable, '-m', 'pytest', '-q', '-x', '-p',
                               'no:cacheprovider', *mutation.tests], cwd=ROOT,
                              capture_output=True, text=True, check=False)
    finally:
        path.write_text(original)
    lines = done.stdout.strip().splitlines() or ['']
    # The summary line, and the first assertion that failed (what caught it).
    why = next((line.strip() for line in lines if line.startswith('E ')), '')
    return done.returncode != 0, time.monotonic() - start, f'{lines[-1]}; {why[:160]}'


def main(names: list[str]) -> int:
    chosen = [m for m in MUTATIONS if not names or m.name in names]
    missed = 0
    for mutation in chosen:
        caught, seconds, last = run(mutation)
        missed += not caught
        print(f'{"caught" if caught else "MISSED"}  {mutation.name}: {mutation.what} '
              f'({seconds:.0f} s; {last})', flush=True)
    return 1 if missed else 0


if __name__ == '__main__':
    sys.exit(main(sys.argv[1:]))
