"""view.html (ltlabs.report.viewer), the automata drawings (ltlabs.report.automata) and the page in
a real headless Chromium (tests/report/browser.py)."""

from __future__ import annotations

import base64
import dataclasses
import itertools
import json
import re
from pathlib import Path

import numpy as np
import pytest
from browser import check_view, summary_of
from report_synthetic import make_team

from ltlabs.cli import main
from ltlabs.errors import LtlabsError
from ltlabs.report import automata
from ltlabs.report.viewer import keep_samples, view_data, view_html

ROOT = Path(__file__).resolve().parents[2]


def _data(page: str) -> dict:
    m = re.search(r'<script id="data" type="application/json">(.*?)</script>', page, re.S)
    assert m
    return json.loads(m.group(1))


def _f32(b64: str) -> np.ndarray:
    return np.frombuffer(base64.b64decode(b64), dtype="<f4")


@pytest.fixture(scope="module")
def report(tmp_path_factory, synthetic):
    from ltlabs.report import write_report

    mission, plan, trace = synthetic
    out = tmp_path_factory.mktemp("view")
    summary = write_report(mission, plan, trace, out, animation=False)
    return out, summary


def test_page_is_self_contained(report):
    out, summary = report
    page = (out / "view.html").read_text(encoding="utf-8")
    # nothing the browser would fetch: no src/href attribute, no url(), no import, no fetch
    assert not re.search(r"\b(src|href)\s*=", page)
    assert not re.search(r"url\(|@import|\bfetch\(|XMLHttpRequest|import\s*\(", page)
    assert "default-src 'none'" in page  # and the page forbids it (CSP)
    d = _data(page)
    assert d["samples"] == d["samples_total"] == summary["samples"]
    assert d["verification"]["status"] == summary["verification"]["status"]


def test_page_data_equal_the_trace(report, synthetic):
    """Independent oracle: the trace's arrays, decoded from the page's base64."""
    out, _ = report
    _, _, trace = synthetic
    d = _data((out / "view.html").read_text(encoding="utf-8"))
    T, L = trace.t.size, trace.link_center.shape[1]
    c = _f32(d["centers"]).reshape(T, L, 3)
    np.testing.assert_allclose(c[..., :2], trace.link_center, rtol=1e-6, atol=1e-5)
    A = _f32(d["shapes"]).reshape(T, L, 6)
    for k, l in itertools.product((0, T // 2, T - 1), range(L)):
        R, s = trace.link_rotation[k, l], trace.link_semi_axes[l]
        M = R @ np.diag(s**2) @ R.T  # 2-D: the ellipse's shape matrix
        np.testing.assert_allclose(A[k, l, [0, 1, 3]], [M[0, 0], M[1, 1], M[0, 1]], atol=1e-5)
    tau = _f32(d["series"]["tau"]).reshape(T, -1)
    for i, a in enumerate(trace.agents):
        np.testing.assert_allclose(tau[:, i], np.sqrt((trace.tau[a] ** 2).sum(1)), rtol=1e-5)
    assert [r["peak_tau"] for r in d["rounds"]] == [[None] * 3] * 2  # the synthetic has none


def test_page_carries_the_integration_peak(synthetic):
    """RoundRecord.max_tau (the peak over every RHS evaluation, above the samples' peak) is what
    the ‖τ‖ chart's dashed line shows, per round and agent."""
    from report_synthetic import make_mission, make_trace

    trace = make_trace()
    for k, rec in enumerate(trace.rounds):
        rec.max_tau = {a: 100.0 * (k + 1) + i for i, a in enumerate(trace.agents)}
    d = view_data(make_mission(), trace, {"status": "ok", "plan": {}, "verification": None})
    assert [r["peak_tau"] for r in d["rounds"]] == [[100.0, 101.0, 102.0], [200.0, 201.0, 202.0]]


def test_decimation_keeps_rounds_and_events():
    _, trace = make_team(3, per_round=500, rounds=4)
    idx = keep_samples(trace, 60)
    assert idx.size <= 60 + 2 * 4 + 2
    r = trace.round
    for k in range(4):
        sel = np.flatnonzero(r == k)
        assert sel[0] in idx and sel[-1] in idx
    assert np.all(np.diff(idx) > 0)


def test_hundred_agents_decimate_in_time_not_agents(tmp_path):
    mission, trace = make_team(100, per_round=400, rounds=4)
    from report_synthetic import FakePlan

    from ltlabs.report.summary import summary_dict

    plan = FakePlan(agents={}, cost=0.0)
    summary = {"status": "ok", "plan": {}, "verification": None}
    budget = 2_000_000
    page = view_html(mission, trace, summary, max_bytes=budget)
    assert len(page.encode()) <= budget
    d = _data(page)
    assert len(d["agents"]) == 100 and len(d["link_agent"]) == trace.link_center.shape[1]
    assert d["samples"] < trace.t.size
    assert summary_dict is not None and plan is not None


def test_lasso_against_spot(tmp_path):
    """The lasso's word is accepted by Spot (Buchi.accepts), every lasso node is on a path back
    to an accepting node, and a word B rejects has an empty lasso."""
    from ltlabs.logic import translate
    from ltlabs.spec import load_mission

    mission = load_mission(ROOT / "specs" / "paper_cdc2017.yaml")
    b = translate(mission.agent("a3").task)
    plan = {"prefix": ["pi1", "pi3", "pi2"], "suffix": ["pi2"]}
    lasso = automata.agent_lasso(mission, "a3", plan, b)
    lab = [frozenset(mission.region(r).labels) for r in lasso.regions]
    assert b.accepts(lab[: lasso.loop], lab[lasso.loop :])
    assert lasso.nodes and any(b.accepting[q] for _, q in lasso.nodes)
    # states_at agrees with Spot-driven stepping from q0 (Buchi.states_after) at every position
    for p in range(len(lab)):
        reach = set(np.flatnonzero(b.states_after(lab[: p + 1])).tolist())
        assert set(lasso.states_at(p)) <= reach and lasso.states_at(p)
    bad = automata.agent_lasso(mission, "a3", {"prefix": ["pi1", "pi2"], "suffix": ["pi2"]}, b)
    assert not bad.nodes


def test_product_html_and_its_refusal(tmp_path, capsys, monkeypatch):
    spec = str(ROOT / "specs" / "paper_cdc2017.yaml")
    assert main(["product", spec, "--format", "html", "--agent", "a1"]) == 0
    page = capsys.readouterr().out
    assert page.startswith("<!DOCTYPE html>") and "<script" not in page
    # a1's plan word pi1 pi2 (pi1)^ω: lasso states are (pi1, ·), (pi2, ·) only, ≥ 1 accepting
    hot = re.findall(r'<g class="st lasso" id="p-a1-(\w+)-q(\d+)"', page)
    assert {r for r, _ in hot} == {"pi1", "pi2"}
    monkeypatch.setattr(automata, "MAX_STATES", 2)
    assert main(["product", spec, "--format", "html", "--agent", "a1"]) == 1
    err = capsys.readouterr().err
    assert "has 3 states and" in err and "readable up to 2 states" in err
    with pytest.raises(LtlabsError):
        automata.product_html(__import__("ltlabs.spec", fromlist=["x"]).load_mission(spec), "zz")


def test_view_command(report, tmp_path, capsys):
    out, _ = report
    # the synthetic run names no spec file: the command says so
    assert main(["view", str(out)]) == 1
    assert "give --spec" in capsys.readouterr().err
    foreign = tmp_path / "mine.html"
    foreign.write_text("mine")
    assert main(["view", str(tmp_path)]) == 1  # no summary
    assert "no summary.json" in capsys.readouterr().err
    assert foreign.read_text() == "mine"


def test_view_in_chromium(report, tmp_path):
    """The synthetic report's page in headless Chromium: file://, no network request, no
    console error, a drawn canvas, the scrubber moves the frame and the plan row, the verdict is
    summary.json's."""
    out, _ = report
    m = check_view(out / "view.html", summary_of(out), tmp_path / "profile")
    # the synthetic's second round is plan round 2 of a 2-round suffix plan: it wraps to row 0
    assert m["rows"] == ("0", "0")


@pytest.mark.slow
def test_a_real_run_in_chromium(tmp_path):
    """``ltlabs run`` (team_meeting: 5 executed rounds, about 6 s simulated wall time) writes a
    view.html that passes the browser checks, with the plan row following the cursor and the
    agents' automaton states highlighted."""
    out = tmp_path / "run"
    spec = str(ROOT / "specs" / "team_meeting.yaml")
    assert main(["run", spec, "--out", str(out), "--no-animation", "--quiet"]) == 0
    summary = summary_of(out)
    assert "view.html" in summary["files"]
    m = check_view(out / "view.html", summary, tmp_path / "profile")
    assert m["rows"][0] != m["rows"][1]
    assert m["automata"][0] >= 1 and m["automata"][1] >= 1
    # ltlabs view rewrites the same page from the run directory
    (out / "view.html").unlink()
    assert main(["view", str(out), "--spec", spec]) == 0
    assert (out / "view.html").stat().st_size > 10_000


def test_view_data_for_3d(synthetic):
    from report_synthetic import make_mission, make_trace

    mission, trace = make_mission(dim=3), make_trace(dim=3, per_round=20)
    d = view_data(mission, trace, {"status": "ok", "plan": {}, "verification": None})
    c = _f32(d["centers"]).reshape(trace.t.size, -1, 3)
    np.testing.assert_allclose(c, trace.link_center, atol=1e-5)


def test_view_into_a_no_view_run_dir_is_listed_and_replaceable(tmp_path, capsys):
    """``ltlabs run --no-view`` then ``ltlabs view``: the page is added to summary.json's files,
    so a later run into the directory may replace it; a foreign view.html is never overwritten."""
    from report_synthetic import make_mission, make_plan, make_trace

    from ltlabs.report import write_report
    from ltlabs.report.writer import prepare_out_dir

    out = tmp_path / "run"
    write_report(
        make_mission(), make_plan(), make_trace(per_round=30), out, animation=False, view=False
    )
    assert not (out / "view.html").exists()
    spec = tmp_path / "spec.yaml"  # the synthetic mission as a spec file, for --spec
    spec.write_text(
        "name: synthetic\nworkspace: {radius: 12.0, dim: 2}\nregions:\n"
        "  p1: {center: [-5, -5], radius: 4}\n  p2: {center: [6, -4], radius: 4}\n"
        "  p3: {center: [-3, 6], radius: 4}\nagents:\n"
        + "".join(
            f"  {a}:\n    start: {{base: [{x}, {y}], joints: [0.0]}}\n    sensing_radius: 8.0\n"
            for a, (x, y) in {"a1": (-3, -4), "a2": (3, -4), "a3": (-4, -5)}.items()
        )
    )
    rc = main(["view", str(out), "--spec", str(spec)])
    err = capsys.readouterr().err
    if rc != 0:  # the synthetic starts may fail the spec checks: say why, do not hide it
        pytest.fail(err)
    assert "view.html" in summary_of(out)["files"]
    prepare_out_dir(out)  # a later run may write here (nothing unlisted)
    foreign = tmp_path / "other.html"
    foreign.write_text("<html>mine</html>")
    assert main(["view", str(out), "--spec", str(spec), "--out", str(foreign)]) == 1
    assert foreign.read_text() == "<html>mine</html>"


def test_goal_configurations_lie_in_their_target_regions():
    """The page's goals (first attempt of each round) put every agent's base link inside its
    round's target region, Definition 1's disc r_k − d̄_B (checked from the spec's numbers)."""
    from ltlabs.planning import d_bars_of, plan_mission
    from ltlabs.report.viewer import goal_links
    from ltlabs.sim.trace import RoundRecord, Trace
    from ltlabs.spec import load_mission

    mission = load_mission(ROOT / "specs" / "paper_cdc2017.yaml")
    plan = plan_mission(mission)
    d_bar = d_bars_of(mission)
    from ltlabs.robots.team import build_team

    team = build_team(mission)
    q0 = {
        a.name: team.robots[i].q_from(a.start_base, a.start_joints)
        for i, a in enumerate(mission.agents)
    }
    steps = plan.rounds()
    poses = [team.robots[i].link_poses(q0[a]) for i, a in enumerate(mission.agent_names)]
    c, R = [p[0] for p in poses], [p[1] for p in poses]
    centers, rots = np.concatenate(c)[None], np.concatenate(R)[None]
    L = centers.shape[1]
    trace = Trace(
        agents=tuple(mission.agent_names),
        t=np.zeros(1),
        round=np.zeros(1, dtype=int),
        q={a: q0[a][None] for a in q0},
        dq={a: 0 * q0[a][None] for a in q0},
        tau={a: 0 * q0[a][None] for a in q0},
        c_hat=np.zeros((1, 3)),
        c_true=np.zeros(3),
        beta=np.ones((1, 3)),
        gamma=np.ones((1, 3)),
        V=np.ones(1),
        link_center=centers,
        link_rotation=rots,
        link_semi_axes=np.concatenate([r.link_semi_axes for r in team.robots]),
        link_agent=np.repeat(np.arange(3), [len(r.link_names) for r in team.robots]),
        link_name=tuple(f"l{i}" for i in range(L)),
        rounds=[
            RoundRecord(
                0,
                "prefix",
                {a: s for a, (s, _) in steps[0].items()},
                {a: d for a, (_, d) in steps[0].items()},
                0.0,
                1.0,
            )
        ],
    )
    (g,) = goal_links(mission, trace)
    assert g is not None
    gc = _f32(g["centers"]).reshape(L, 3)
    for i, a in enumerate(mission.agent_names):
        base = gc[int(np.flatnonzero(trace.link_agent == i)[0]), :2]
        reg = mission.region(steps[0][a][1])
        assert np.linalg.norm(base - np.asarray(reg.center[:2])) <= reg.radius - d_bar[a] + 1e-9


def test_cluster_decimation_keeps_the_surface():
    """Vertex clustering of a fine sphere (11,760 triangles) to 300: at most the target, every
    kept vertex near the unit sphere (a cluster's mean lies inside the hull of its cell's
    vertices), and the shape still encloses most of the ball's volume (divergence theorem)."""
    from ltlabs.report.meshes import cluster_decimate

    nu, nv = 60, 100
    th, ph = np.meshgrid(np.linspace(0, np.pi, nu), np.linspace(0, 2 * np.pi, nv, endpoint=False))
    V = np.stack([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th)], -1).reshape(-1, 3)
    idx = np.arange(nu * nv).reshape(nv, nu)
    F = []
    for i in range(nv):
        for j in range(nu - 1):
            a, b, c, d = idx[i, j], idx[(i + 1) % nv, j], idx[(i + 1) % nv, j + 1], idx[i, j + 1]
            F += [[a, b, c], [a, c, d]]
    F = np.array(F)
    W, G = cluster_decimate(V, F, 300)
    assert 50 <= G.shape[0] <= 300 < F.shape[0]
    r = np.linalg.norm(W, axis=1)
    assert r.max() <= 1 + 1e-9 and r.min() > 0.85
    vol = abs(np.einsum("ij,ij->i", W[G[:, 0]], np.cross(W[G[:, 1]], W[G[:, 2]])).sum()) / 6
    assert 0.8 * 4 / 3 * np.pi < vol <= 4 / 3 * np.pi


@pytest.fixture(scope="module")
def tiago_team():
    from ltlabs.robots.team import build_team
    from ltlabs.spec import load_mission

    mission = load_mission(ROOT / "specs" / "tiago_station.yaml")
    return mission, build_team(mission)


def test_meshes_follow_the_robot_model(tiago_team):
    """The page's mesh placement (link ellipsoid centre c and rotation R of the trace, vertex
    v_link: c + R v_link) against Pinocchio's own placement of the same visual geometry
    (buildGeomFromUrdf VISUAL, reduced with the robot's locked joints, mounted on the planar
    base as a fresh model, updateGeometryPlacements) at a random configuration: each object's
    decimated vertices lie on Pinocchio's placed mesh (within its decimation), and each link's
    mesh centroid lies inside its fitted ellipsoid."""
    import pinocchio as pin

    from ltlabs.report.meshes import robot_meshes
    from ltlabs.robots.builtin import base_model
    from ltlabs.robots.urdf import default_package_dirs

    _, team = tiago_team
    (robot,) = team.robots
    meshes = robot_meshes(robot)
    assert len(meshes) >= 20  # TIAGo's base, casters, wheels, torso, 7 arm links, head
    n_src = sum(m["triangles_source"] for m in meshes)
    n_tri = sum(m["faces"].shape[0] for m in meshes)
    assert n_tri <= 2100 and n_src > 50 * n_tri  # decimated: 105,909 → 1,788 triangles
    # Pinocchio's placement, built here from the URDF
    path = robot.urdf_path
    raw = pin.buildModelFromUrdf(path)
    vis = pin.buildGeomFromUrdf(
        raw, path, pin.GeometryType.VISUAL, package_dirs=default_package_dirs(path)
    )
    lock = [raw.getJointId(n) for n in robot.locked_joints]
    red, (vis_red,) = pin.buildReducedModel(raw, [vis], lock, pin.neutral(raw))
    base, jy = base_model(3, robot.base_height)
    mount = base.addFrame(pin.Frame("m", jy, pin.SE3.Identity(), pin.FrameType.OP_FRAME))
    model, gm = pin.appendModel(base, red, pin.GeometryModel(), vis_red, mount, pin.SE3.Identity())
    assert model.nq == robot.nq
    rng = np.random.default_rng(3)
    lo, hi = np.maximum(model.lowerPositionLimit, -2.0), np.minimum(model.upperPositionLimit, 2.0)
    q = rng.uniform(lo, hi)
    q[:2] = [1.5, -0.7]
    data, gdata = model.createData(), gm.createData()
    pin.updateGeometryPlacements(model, data, gm, gdata, q)
    centers, rotations = robot.link_poses(q)
    semi = np.asarray(robot.link_semi_axes)
    by_link: dict[int, list] = {}
    for m in meshes:
        c, R = centers[m["link"]], rotations[m["link"]]
        world = m["vertices"] @ R.T + c  # what the page draws
        k = gm.getGeometryId(m["name"])
        o = gm.geometryObjects[k]
        M = gdata.oMg[k]
        if hasattr(o.geometry, "vertices"):
            ref = np.asarray(o.geometry.vertices(), float).reshape(-1, 3) @ M.rotation.T
            ref += M.translation
        else:
            ref = M.translation[None]  # a primitive: its centre
        size = float(np.max(np.ptp(ref, axis=0))) if ref.shape[0] > 1 else 0.0
        if ref.shape[0] > 1:
            # every drawn vertex near the true mesh: within a quarter of the object's size
            d = np.min(np.linalg.norm(world[:, None, :] - ref[None], axis=2), axis=1)
            assert d.max() <= 0.25 * size + 0.01, (m["name"], d.max(), size)
            # cluster means stay inside the true mesh's box and span most of it
            assert (world.min(0) >= ref.min(0) - 1e-6).all(), m["name"]
            assert (world.max(0) <= ref.max(0) + 1e-6).all(), m["name"]
            assert np.max(np.ptp(world, axis=0)) >= 0.5 * size, m["name"]
        else:
            box = (world.min(0) - 1e-6 <= ref[0]) & (ref[0] <= world.max(0) + 1e-6)
            assert box.all(), m["name"]  # the primitive's centre inside its tessellation's box
        by_link.setdefault(m["link"], []).append(world)
    for link, parts in by_link.items():
        x = np.vstack(parts).mean(0) - centers[link]
        y = rotations[link].T @ x / semi[link]
        assert float(y @ y) <= 1.0, (robot.link_names[link], float(y @ y))


def test_tiago_page_carries_meshes_and_products(tiago_team, tmp_path):
    """view_data of a one-sample TIAGo trace: meshes with their links and the rotations of the
    meshed links; the product T_t ⊗ B_t drawn, its highlighted states among the SVG's lasso
    states, the region of each being the plan word's at that row."""
    from ltlabs.planning import plan_mission
    from ltlabs.report.summary import plan_dict
    from ltlabs.sim.trace import Trace

    mission, team = tiago_team
    (robot,) = team.robots
    a = mission.agents[0]
    q0 = robot.q_from(a.start_base, a.start_joints)
    c, R = robot.link_poses(q0)
    L = c.shape[0]
    trace = Trace(
        agents=(a.name,),
        t=np.zeros(1),
        round=np.zeros(1, dtype=int),
        q={a.name: q0[None]},
        dq={a.name: 0 * q0[None]},
        tau={a.name: 0 * q0[None]},
        c_hat=np.zeros((1, 1)),
        c_true=np.zeros(1),
        beta=np.ones((1, 1)),
        gamma=np.ones((1, 1)),
        V=np.ones(1),
        link_center=c[None],
        link_rotation=R[None],
        link_semi_axes=np.asarray(robot.link_semi_axes),
        link_agent=np.zeros(L, dtype=int),
        link_name=tuple(robot.link_names),
        rounds=[],
    )
    plan = plan_dict(plan_mission(mission))
    d = view_data(mission, trace, {"status": "ok", "plan": plan, "verification": None})
    assert d["meshes"] and d["mesh_links"] == sorted({m["link"] for m in d["meshes"]})
    rot = _f32(d["rotations"]).reshape(1, len(d["mesh_links"]), 3, 3)
    np.testing.assert_allclose(rot[0], R[d["mesh_links"]], atol=1e-6)
    (au,) = d["automata"]
    svg = au["product_svg"]
    # the byte budget counts the meshes and their rotations: 3,000 samples into 1.5 MB
    T = 3000
    long = dataclasses.replace(
        trace,
        t=np.linspace(0.0, 30.0, T),
        round=np.zeros(T, dtype=int),
        q={a.name: np.repeat(q0[None], T, 0)},
        dq={a.name: np.zeros((T, q0.size))},
        tau={a.name: np.zeros((T, q0.size))},
        c_hat=np.zeros((T, 1)),
        beta=np.ones((T, 1)),
        gamma=np.ones((T, 1)),
        V=np.ones(T),
        link_center=np.repeat(c[None], T, 0),
        link_rotation=np.repeat(R[None], T, 0),
    )
    page = view_html(
        mission, long, {"status": "ok", "plan": plan, "verification": None}, max_bytes=1_500_000
    )
    assert len(page.encode()) <= 1_500_000 and 20 < _data(page)["samples"] < T
    lasso_ids = set(re.findall(r'<g class="st lasso" id="([^"]+)"', svg))
    word = plan["agents"][a.name]["prefix"] + plan["agents"][a.name]["suffix"]
    for row, ids in enumerate(au["product_states"]):
        assert ids and set(ids) <= lasso_ids
        region = word[min(row, len(word) - 1)]
        assert all(i.startswith(f"p-{a.name}-{region}-q") for i in ids)


def test_product_in_the_page_is_refused_above_the_limit(tiago_team, monkeypatch):
    from ltlabs.logic import translate
    from ltlabs.report.viewer import _product_entry

    mission, team = tiago_team
    a = mission.agents[0]
    b = translate(a.task)
    lasso = automata.agent_lasso(mission, a.name, {"prefix": ["dock"], "suffix": ["station"]}, b)
    monkeypatch.setattr(automata, "MAX_STATES", 1)
    out = _product_entry(mission, a.name, b, lasso, dict(team.d_bar), 2)
    assert "product_svg" not in out
    assert "states and" in out["product_note"] and "readable up to 1 states" in out["product_note"]


@pytest.mark.slow
def test_a_urdf_run_in_chromium(tmp_path):
    """``ltlabs run specs/tiago_station.yaml`` (one TIAGo, one round of 6 s simulated): its
    view.html shows the visual meshes first, the toggle to the ellipsoids changes the rendered
    frame, and both automata (B_t and T_t ⊗ B_t) are drawn with a highlighted state."""
    out = tmp_path / "run"
    spec = str(ROOT / "specs" / "tiago_station.yaml")
    assert main(["run", spec, "--out", str(out), "--no-animation", "--quiet"]) == 0
    summary = summary_of(out)
    m = check_view(out / "view.html", summary, tmp_path / "profile", meshes=True)
    assert m["automata"][0] == 2 and m["automata"][1] >= 2
    assert (out / "view.html").stat().st_size <= 10_000_000
