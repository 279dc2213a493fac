"""mower-sim run --plot, mower-launch --plot and mower-report --plot draw one figure: the same
panels from the same function (report.plot_tracking_traces writes them into the PNG), the same
pixels below the title."""

import subprocess
import sys

import numpy as np
from PIL import Image

from mower_sim.reports.scenario_report import TRACKING_PANELS

RUN = ['--set', 'mower_sim.duration=3']


def panels(png):
    return tuple(Image.open(png).text['Panels'].split('|'))


def test_the_three_commands_draw_the_same_figure_of_a_run(tmp_path):
    sim = subprocess.run([sys.executable, '-m', 'mower_sim.cli', 'run', 'circle', *RUN,
                          '--plot', str(tmp_path / 'sim.png')], capture_output=True, text=True,
                         timeout=300)
    assert sim.returncode == 0, sim.stderr
    bag = tmp_path / 'bag'
    launch = subprocess.run([sys.executable, '-m', 'mower_sim.graph.launcher', '--no-progress',
                             '--scenario', 'circle', '--duration', '3', '--record', str(bag),
                             '--plot', str(tmp_path / 'launch.png')], capture_output=True,
                            text=True, timeout=600)
    assert launch.returncode == 0, launch.stderr
    report = subprocess.run([sys.executable, '-m', 'mower_sim.reports.report_bag', str(bag),
                             '--plot', str(tmp_path / 'report.png')], capture_output=True,
                            text=True, timeout=300)
    assert report.returncode == 0, report.stderr
    assert panels(tmp_path / 'sim.png') == panels(tmp_path / 'launch.png') == \
        panels(tmp_path / 'report.png') == TRACKING_PANELS
    # And the same pixels below the title (the top 5 % of the figure): the lockstep graph's
    # run is the offline run's, bit for bit, and the bag holds it.
    sim, launched, reported = (below_title(tmp_path / f)
                               for f in ('sim.png', 'launch.png', 'report.png'))
    assert np.array_equal(sim, launched) and np.array_equal(launched, reported)


def below_title(png):
    image = np.asarray(Image.open(png).convert('RGB'))
    return image[int(0.05 * len(image)):]
