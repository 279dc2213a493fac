"""``mower-sim chattering``: the ripple before and after the smoothing, and its figure."""

import json

from mower_sim.offline.bands import BANDS
from mower_sim.cli import main


def test_chattering_study_shows_the_ripple_gone_in_every_window(tmp_path, capsys):
    out, fig = tmp_path / 'chat.json', tmp_path / 'circle.png'
    assert main(['chattering', '--json', str(out), '--plot', str(fig)]) == 0
    rows = json.loads(out.read_text())['rows']
    assert {r['run'] for r in rows} >= {'circle', 'detour (0.1 m/s turns)'}
    for r in rows:
        # Before: volts of chattering in every window (the start, the junctions).
        assert max(r['before'].values()) > 2.0, r
        # After: within the transient band everywhere, whichever window.
        assert max(r['after'].values()) <= BANDS['detour'].transient_ripple, r
    assert fig.stat().st_size > 10_000
    assert '| circle | 0.5-5 s |' in capsys.readouterr().out
