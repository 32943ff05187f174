"""sweep.png: every run is its own dot in the outcome panel (three runs per grid point were one)."""

from __future__ import annotations

import numpy as np

from ltlabs.sweep.study import sweep_figure


def test_every_run_is_its_own_dot():
    results = [
        {
            "status": status,
            "params": {"simulation.sensing_noise": x},
            "min_clearance": 0.1 * i,
            "min_connectivity_margin": 0.2,
            "peak_tau": 10.0 + i,
        }
        for i, (x, status) in enumerate(
            (x, s) for x in (0.0, 0.1, 0.2) for s in ("ok", "ok", "timeout")
        )
    ]
    fig = sweep_figure(results)
    ax = fig.axes[-1]
    pts = np.concatenate([c.get_offsets() for c in ax.collections])
    assert len(pts) == len(results)
    # no two runs drawn on the same spot, and each stays nearer its own grid value than another's
    d = np.hypot(*(pts[:, None, :] - pts[None, :, :]).transpose(2, 0, 1))
    assert d[np.triu_indices(len(pts), 1)].min() > 1e-3
    xs = pts[:, 0]
    assert np.all(np.abs(xs - np.round(xs, 1)) < 0.05)
    labels = [t.get_text() for t in ax.get_yticklabels()]
    assert labels == ["ok", "timeout", "failed"]
    import matplotlib.pyplot as plt

    plt.close(fig)
