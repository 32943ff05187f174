"""Layout of the report figures: nothing clipped or overlapping (checked with matplotlib's own
renderer on every text), the 3-D side view, torque limits on tau.png, large teams."""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.collections import LineCollection
from report_synthetic import make_mission, make_team, make_trace

from ltlabs.report import plots, scene, style
from ltlabs.report.animation import write_animation

FIGURES = ("workspace", "beta", "tau", "c_tilde", "V")


def build(name, mission, trace):
    if name == "workspace":
        return scene.workspace_figure(mission, trace)
    if name == "tau":
        return plots.tau_figure(trace, mission)
    return getattr(plots, f"{name}_figure")(trace)


def _legend_texts(legend):
    return [] if legend is None else [legend.get_title(), *legend.get_texts()]


def texts_of(fig, *, placed_only=False):
    """Every text drawn on the figure with its extent in pixels: figure texts and legends, and
    per axes its titles, axis labels, the tick labels actually drawn (inside the view) and
    legend; with ``placed_only``, not the annotations in data coordinates (region labels, round
    marks), which may lie over the plot by design."""
    renderer = fig.canvas.get_renderer()
    fig.draw(renderer)
    texts = [*fig.texts]
    for leg in fig.legends:
        texts += _legend_texts(leg)
    for ax in fig.axes:
        if not ax.axison:
            continue
        texts += [ax.title, ax._left_title, ax._right_title, ax.xaxis.label, ax.yaxis.label]
        for axis in (ax.xaxis, ax.yaxis):
            texts += [tick.label1 for tick in axis._update_ticks() if tick.label1.get_visible()]
        texts += _legend_texts(ax.get_legend())
        if not placed_only:
            texts += ax.texts
    return [
        (t, t.get_window_extent(renderer))
        for t in texts
        if t.get_visible() and t.get_text().strip()
    ]


CASES = {
    "paper-like 2D": lambda: (make_mission(), make_trace()),
    "3D": lambda: (make_mission(dim=3), make_trace(dim=3, per_round=40)),
    "12 agents": lambda: make_team(12, per_round=30),
    "5 agents 3D": lambda: make_team(5, dim=3, rounds=4, per_round=30),
}


@pytest.mark.parametrize("case", list(CASES))
@pytest.mark.parametrize("name", FIGURES)
def test_nothing_clipped_or_overlapping(case, name):
    mission, trace = CASES[case]()
    fig = build(name, mission, trace)
    canvas = fig.bbox
    for t, box in texts_of(fig):
        assert box.x0 >= canvas.x0 - 0.5 and box.x1 <= canvas.x1 + 0.5, t.get_text()
        assert box.y0 >= canvas.y0 - 0.5 and box.y1 <= canvas.y1 + 0.5, t.get_text()
    placed = texts_of(fig, placed_only=True)
    assert placed
    # Pairwise overlap of the placed texts' boxes (vectorised), by more than one pixel.
    B = np.array([[b.x0, b.y0, b.x1, b.y1] for _, b in placed])
    ox = np.minimum(B[:, None, 2], B[None, :, 2]) - np.maximum(B[:, None, 0], B[None, :, 0])
    oy = np.minimum(B[:, None, 3], B[None, :, 3]) - np.maximum(B[:, None, 1], B[None, :, 1])
    hit = np.triu((ox > 1.0) & (oy > 1.0), 1)
    pairs = [(placed[a][0].get_text(), placed[b][0].get_text()) for a, b in np.argwhere(hit)]
    assert not pairs


def test_3d_side_view_shows_every_height():
    mission, trace = make_team(5, dim=3, rounds=2, per_round=30)
    fig = scene.workspace_figure(mission, trace)
    side = [ax for ax in fig.axes if (ax.get_xlabel(), ax.get_ylabel()) == ("x [m]", "z [m]")]
    top = [ax for ax in fig.axes if ax.get_ylabel() == "y [m]"]
    assert len(side) == len(top) == 2  # one side view under each round's top view
    # Brute force: the z range of every link ellipsoid surface and every region ball.
    u = np.random.default_rng(0).normal(size=(4000, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    zs = []
    for k in range(trace.t.size):
        for link in range(len(trace.link_name)):
            R, s = trace.link_rotation[k, link], trace.link_semi_axes[link]
            z = trace.link_center[k, link, 2] + (u * s) @ R[2]
            zs += [z.min(), z.max()]
    zs += [r.center[2] + sign * r.radius for r in mission.regions for sign in (-1, 1)]
    for ax in side:
        lo, hi = ax.get_ylim()
        assert lo <= min(zs) and hi >= max(zs)
        # Same scale on x and z: a 1 m circle stays round.
        w, h = ax.get_window_extent().width, ax.get_window_extent().height
        (x0, x1), (z0, z1) = ax.get_xlim(), ax.get_ylim()
        assert (w / (x1 - x0)) == pytest.approx(h / (z1 - z0), rel=0.02)
        assert ax.get_position().x0 == pytest.approx(top[side.index(ax)].get_position().x0)


def reach_plane_points(trace, agent, k, rng):
    """Brute force for the arm view: surface points of the agent's links at sample ``k`` in
    (horizontal distance along the base→farthest-link-centre direction, height z)."""
    links = np.flatnonzero(trace.link_agent == agent)
    C = trace.link_center[k, links]
    rel = C[:, :2] - C[0, :2]
    u = rel[np.argmax(np.linalg.norm(rel, axis=1))]
    u = u / np.linalg.norm(u)
    pts = []
    for j, link in enumerate(links):
        d = rng.normal(size=(3000, 3))
        d /= np.linalg.norm(d, axis=1, keepdims=True)
        p = C[j] + (d * trace.link_semi_axes[link]) @ trace.link_rotation[k, link].T
        pts.append(np.column_stack([(p[:, :2] - C[0, :2]) @ u, p[:, 2]]))
    return np.vstack(pts)


def test_3d_arm_views_hold_each_agents_links_large():
    """Under each round, one panel per agent in the vertical plane of its reach: every surface
    point of its links (brute force, every sample) inside, equal scales, and the links span at
    least half the panel (on the xz view of the whole workspace they span a few per cent)."""
    mission, trace = make_team(3, dim=3, rounds=2, per_round=15)
    fig = scene.workspace_figure(mission, trace)
    arm = [ax for ax in fig.axes if ax.get_gid() == "arm view"]
    assert [ax.get_title() for ax in arm] == list(trace.agents) * 2
    rng = np.random.default_rng(1)
    for i in range(len(trace.agents)):
        pts = np.vstack([reach_plane_points(trace, i, k, rng) for k in range(trace.t.size)])
        for ax in arm[i :: len(trace.agents)]:
            (x0, x1), (z0, z1) = ax.get_xlim(), ax.get_ylim()
            assert x0 <= pts[:, 0].min() and pts[:, 0].max() <= x1
            assert z0 <= pts[:, 1].min() and pts[:, 1].max() <= z1
            span = max(np.ptp(pts[:, 0]) / (x1 - x0), np.ptp(pts[:, 1]) / (z1 - z0))
            assert span >= 0.5
            box = ax.get_window_extent()
            assert box.width / (x1 - x0) == pytest.approx(box.height / (z1 - z0), rel=0.02)
    # The drawn shadows: the filled collection at the round's end equals the brute force's
    # extent along the reach axis (support function in direction ±x).
    from matplotlib.collections import EllipseCollection

    end = int(np.flatnonzero(trace.round == 0)[-1])
    pts = reach_plane_points(trace, 0, end, rng)
    c, w, h, ang, ext = scene.arm_view(trace, 0, [end])
    assert (c[0, :, 0] + ext[0, :, 0]).max() == pytest.approx(pts[:, 0].max(), rel=0.01)
    # the drawn ellipses' support along the reach axis is that half-extent
    a = np.radians(ang[0])
    np.testing.assert_allclose(np.hypot(w[0] / 2 * np.cos(a), h[0] / 2 * np.sin(a)), ext[0, :, 0])
    assert (c[0, :, 1] - ext[0, :, 1]).min() == pytest.approx(pts[:, 1].min(), abs=0.01)
    colls = [x for x in arm[0].collections if isinstance(x, EllipseCollection)]
    assert len(colls) == 2  # start (dashed) and end (filled)
    np.testing.assert_allclose(colls[1].get_offsets(), c[0])


def test_large_3d_team_has_no_arm_views_and_says_so():
    mission, trace = make_team(scene.ARM_VIEWS_MAX + 1, dim=3, rounds=1, per_round=10)
    fig = scene.workspace_figure(mission, trace)
    assert not [ax for ax in fig.axes if ax.get_gid() == "arm view"]
    assert f"arm views: ≤ {scene.ARM_VIEWS_MAX} agents" in fig.texts[0].get_text().replace(
        "\n", " "
    )


def test_shadow_on_xz_is_the_projection():
    """Support function of the xz shadow = brute-force support of the ellipsoid surface
    projected on xz (the same oracle as the xy test in test_report.py)."""
    rng = np.random.default_rng(5)
    Q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    s, c = rng.uniform(0.2, 2.0, 3), rng.normal(size=3)
    u = rng.normal(size=(40000, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    pts = c + (u * s) @ Q.T
    cc, w, h, ang = scene.ellipse_shadow(c, Q, s, plane=(0, 2))
    np.testing.assert_allclose(cc, c[[0, 2]])
    e1 = np.array([np.cos(np.radians(ang)), np.sin(np.radians(ang))])
    e2 = np.array([-e1[1], e1[0]])
    for phi in rng.uniform(0, 2 * np.pi, 8):
        d = np.array([np.cos(phi), np.sin(phi)])
        brute = np.max((pts[:, [0, 2]] - c[[0, 2]]) @ d)
        assert np.hypot(w / 2 * (d @ e1), h / 2 * (d @ e2)) == pytest.approx(brute, rel=2e-3)


def _limit_lines(fig):
    ys = set()
    for ax in fig.axes:
        for coll in ax.collections:
            if isinstance(coll, LineCollection):
                for seg in coll.get_segments():
                    if np.allclose(seg[:, 1], seg[0, 1]):  # horizontal
                        ys.add(round(float(seg[0, 1]), 9))
    return ys


def test_tau_shows_the_torque_limit():
    mission, trace = make_team(3, per_round=30)  # torque_limit 50, |τ| ~ N(0, 20)
    fig = plots.tau_figure(trace, mission)
    assert _limit_lines(fig) == {50.0, -50.0}
    assert "torque limit" in fig.texts[0].get_text()
    # Without the mission (or with no limit) no limit lines and no mention.
    fig = plots.tau_figure(trace)
    assert _limit_lines(fig) == set()
    assert "torque limit" not in fig.texts[0].get_text()


def test_tau_names_a_limit_far_above_the_peak():
    from dataclasses import replace

    mission, trace = make_team(2, per_round=30)
    agents = tuple(replace(a, robot=replace(a.robot, torque_limit=1e4)) for a in mission.agents)
    fig = plots.tau_figure(trace, replace(mission, agents=agents))
    assert _limit_lines(fig) == set()
    texts = [t.get_text() for ax in fig.axes for t in ax.texts]
    assert texts.count("limit ±10000 (off scale)") == 2


def test_per_component_limits_drawn_per_component():
    from dataclasses import replace

    mission, trace = make_team(1, per_round=30)
    (a,) = mission.agents
    one = replace(a, robot=replace(a.robot, torque_limit=(40.0, 45.0, 30.0)))
    fig = plots.tau_figure(trace, replace(mission, agents=(one,)))
    assert _limit_lines(fig) == {40.0, -40.0, 45.0, -45.0, 30.0, -30.0}


def test_3d_gif_has_both_views(tmp_path):
    from PIL import Image

    mission, trace = make_team(4, dim=3, rounds=2, per_round=20)
    p = write_animation(mission, trace, tmp_path / "a.gif", max_frames=10)
    with Image.open(p) as im:
        assert im.n_frames == 10
        w, h = im.size
        first = np.asarray(im.convert("RGB"))
        im.seek(9)
        last = np.asarray(im.convert("RGB"))
    assert h > 1.2 * w  # the side view under the top view
    assert not np.array_equal(first, last)
    # Moving content in the lower (side view) part too: the links change height.
    lower = slice(int(0.8 * h), int(0.95 * h))
    assert not np.array_equal(first[lower], last[lower])


@pytest.mark.parametrize("case", list(CASES))
@pytest.mark.parametrize("name", FIGURES)
def test_legends_never_cover_data(case, name):
    """Every legend (of an axes or of the figure) lies outside every axes' data area."""
    mission, trace = CASES[case]()
    fig = build(name, mission, trace)
    renderer = fig.canvas.get_renderer()
    fig.draw(renderer)
    legends = [*fig.legends, *(ax.get_legend() for ax in fig.axes if ax.get_legend())]
    areas = [ax.get_window_extent(renderer) for ax in fig.axes if ax.axison]
    for leg in legends:
        box = leg.get_window_extent(renderer)
        for area in areas:
            ox = min(box.x1, area.x1) - max(box.x0, area.x0)
            oy = min(box.y1, area.y1) - max(box.y0, area.y0)
            assert not (ox > 1.0 and oy > 1.0), [t.get_text() for t in leg.get_texts()][:3]


def test_tau_components_are_named_styled_apart_and_clipped_visibly():
    """Components carry the robot's coordinate names (paper agent: base x, base y, θ); 11
    components get 11 distinct (colour, style) pairs; one spike no longer sets the axis, and the
    samples beyond it are marked on the edge."""
    mission, trace = make_team(1, per_round=200, rounds=2)
    name = trace.agents[0]
    assert plots.coordinate_names(mission, name, 3) == ["base x", "base y", "θ"]
    styles = {plots.component_style(c) for c in range(11)}
    assert len(styles) == 11
    trace.tau[name][0, 0] = -2000.0  # a t = 0 outlier
    fig = plots.tau_figure(trace, mission)
    ax = fig.axes[0]
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert legend == ["base x", "base y", "θ"]
    lo, hi = ax.get_ylim()
    rest = np.abs(trace.tau[name][1:]).max()
    assert lo > -3 * rest and hi < 3 * rest  # the curve, not the spike, sets the axis
    marks = [ln for ln in ax.get_lines() if ln.get_gid() == "clipped"]
    assert len(marks) == 1 and marks[0].get_xdata()[0] == trace.t[0]
    assert "min -2000" in ax.get_legend().get_title().get_text()


def test_gif_keeps_every_agents_colour_in_every_frame(tmp_path):
    """The GIF palette holds each agent's colour as drawn (the 0.8-alpha fill over white), so
    every frame shows every agent in its own colour (a median cut alone turned a5 grey)."""
    from PIL import Image, ImageSequence

    mission, trace = make_team(8, per_round=20, rounds=2)
    path = write_animation(mission, trace, tmp_path / "a.gif", max_frames=6)
    fills = [
        tuple(round(255 * (0.8 * float(x) + 0.2)) for x in c[:3])
        for c in style.agent_colors(len(trace.agents))
    ]
    with Image.open(path) as im:
        frames = [np.asarray(f.convert("RGB")).reshape(-1, 3) for f in ImageSequence.Iterator(im)]
    assert len(frames) == 6
    for px in frames:
        present = np.unique(px, axis=0).astype(int)
        # Agg's blending may round the fill by a level or two; a mapped-away colour is far off
        missing = [f for f in fills if np.abs(present - np.array(f)).max(axis=1).min() > 3]
        assert not missing


@pytest.mark.parametrize("n", [1, 3, 10, 11, 24, 60, 61, 130])
def test_agent_colours_are_matplotlibs_tab_maps(n):
    """The colour tables (kept out of matplotlib so view.html needs no matplotlib) are
    matplotlib's tab10 (≤ 10 agents), then tab20, tab20b and tab20c, cycled."""
    from matplotlib import colormaps

    if n <= 10:
        expected = [tuple(colormaps["tab10"](i)) for i in range(n)]
    else:
        pool = [tuple(colormaps[m](k)) for m in ("tab20", "tab20b", "tab20c") for k in range(20)]
        expected = [pool[i % 60] for i in range(n)]
    assert style.agent_colors(n) == expected
