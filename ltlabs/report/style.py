"""What the figures, the animation and the run viewer share without matplotlib: each agent's
colour, each agent's base link and the trace's round segments (``view.html`` is written in the
run's own process while the figures are drawn in others, :mod:`ltlabs.report.parallel`, so it
must not import matplotlib for its colours: 0.2 s of CPU)."""

from __future__ import annotations

import numpy as np

from ltlabs.sim.trace import Trace

#: Matplotlib's qualitative colour maps tab10, tab20, tab20b and tab20c, entry by entry
#: (``tests/report/test_layout.py`` checks them against ``matplotlib.colormaps``).
TAB10 = "#1f77b4 #ff7f0e #2ca02c #d62728 #9467bd #8c564b #e377c2 #7f7f7f #bcbd22 #17becf".split()
TAB20 = (
    "#1f77b4 #aec7e8 #ff7f0e #ffbb78 #2ca02c #98df8a #d62728 #ff9896 #9467bd #c5b0d5 "
    "#8c564b #c49c94 #e377c2 #f7b6d2 #7f7f7f #c7c7c7 #bcbd22 #dbdb8d #17becf #9edae5"
).split()
TAB20B = (
    "#393b79 #5254a3 #6b6ecf #9c9ede #637939 #8ca252 #b5cf6b #cedb9c #8c6d31 #bd9e39 "
    "#e7ba52 #e7cb94 #843c39 #ad494a #d6616b #e7969c #7b4173 #a55194 #ce6dbd #de9ed6"
).split()
TAB20C = (
    "#3182bd #6baed6 #9ecae1 #c6dbef #e6550d #fd8d3c #fdae6b #fdd0a2 #31a354 #74c476 "
    "#a1d99b #c7e9c0 #756bb1 #9e9ac8 #bcbddc #dadaeb #636363 #969696 #bdbdbd #d9d9d9"
).split()

#: An RGBA colour, each channel in [0, 1] (matplotlib's form).
Color = tuple[float, float, float, float]


def rgba(hex_color: str) -> Color:
    """``"#rrggbb"`` as an opaque RGBA tuple.

    >>> rgba("#ff0000")
    (1.0, 0.0, 0.0, 1.0)
    """
    r, g, b = (int(hex_color[k : k + 2], 16) / 255 for k in (1, 3, 5))
    return (r, g, b, 1.0)


def agent_colors(n: int) -> list[Color]:
    """One colour per agent: tab10 up to 10 agents, else tab20, tab20b and tab20c (60 distinct
    colours), cycled beyond."""
    if n <= 10:
        return [rgba(c) for c in TAB10[:n]]
    pool = [rgba(c) for c in (*TAB20, *TAB20B, *TAB20C)]
    return [pool[i % len(pool)] for i in range(n)]


def base_link_indices(trace: Trace) -> list[int]:
    """Index of each agent's base link (link 0 of each agent, the base ellipsoid)."""
    link_agent = np.asarray(trace.link_agent)
    return [int(np.flatnonzero(link_agent == i)[0]) for i in range(len(trace.agents))]


def round_segments(trace: Trace) -> list[tuple[int, np.ndarray]]:
    """Contiguous runs of samples of one round: [(position in ``trace.rounds``, sample
    indices), ...]. ``trace.round`` indexes ``trace.rounds``; ``RoundRecord.index`` is the
    round's number in the plan (idle rounds are skipped by the simulator, so they differ)."""
    r = np.asarray(trace.round)
    if r.size == 0:
        return []
    cuts = np.flatnonzero(np.diff(r) != 0) + 1
    return [(int(r[idx[0]]), idx) for idx in np.split(np.arange(r.size), cuts)]
