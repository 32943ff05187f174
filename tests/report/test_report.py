"""Report on synthetic traces: plot files, animation frames, summary numbers, output ownership."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from PIL import Image
from report_synthetic import make_mission, make_plan, make_trace

from ltlabs.errors import LtlabsError
from ltlabs.report import (
    ellipse_xy,
    format_table,
    frame_indices,
    plot_beta,
    plot_c_tilde,
    plot_tau,
    plot_V,
    plot_workspace,
    prepare_out_dir,
    write_animation,
    write_report,
)
from ltlabs.sim.trace import Trace, Violation

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def assert_real_png(path, min_side=300):
    data = path.read_bytes()
    assert data[:8] == PNG_MAGIC
    assert len(data) > 10_000
    with Image.open(path) as im:
        im.verify()
    with Image.open(path) as im:
        assert min(im.size) >= min_side
        # A drawn figure, not a blank canvas: many distinct colours.
        colours = im.convert("RGB").getcolors(maxcolors=1 << 20)
        assert len(colours) > 50


@pytest.fixture(scope="module")
def report_dir(tmp_path_factory, synthetic):
    mission, plan, trace = synthetic
    out = tmp_path_factory.mktemp("report")
    summary = write_report(mission, plan, trace, out, max_frames=30)
    return out, summary


def test_each_plot_function_writes_a_png(tmp_path, synthetic):
    mission, _, trace = synthetic
    paths = [
        plot_workspace(mission, trace, tmp_path / "w.png"),
        plot_beta(trace, tmp_path / "b.png"),
        plot_tau(trace, tmp_path / "t.png"),
        plot_c_tilde(trace, tmp_path / "c.png"),
        plot_V(trace, tmp_path / "v.png"),
    ]
    for p in paths:
        assert_real_png(p)


def test_workspace_plot_of_a_3d_trace(tmp_path):
    p = plot_workspace(make_mission(dim=3), make_trace(dim=3, per_round=40), tmp_path / "w3.png")
    assert_real_png(p)


def test_write_report_files(report_dir):
    out, summary = report_dir
    expected = {
        "summary.json",
        "trace.npz",
        "workspace.png",
        "beta.png",
        "tau.png",
        "c_tilde.png",
        "V.png",
        "animation.gif",
        "view.html",
    }
    assert set(summary["files"]) == expected
    assert {p.name for p in out.iterdir()} == expected
    for name in expected:
        if name.endswith(".png"):
            assert_real_png(out / name)
    on_disk = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    assert on_disk == json.loads(json.dumps(summary))
    assert on_disk["complete"] is True
    assert on_disk["status"] == "ok" and on_disk["violation"] is None
    assert on_disk["mission"] == "synthetic" and on_disk["cost"] == 42.5
    assert on_disk["plan"]["agents"]["a3"] == {"prefix": ["p1"], "suffix": ["p3", "p2"]}
    assert on_disk["plan"]["rounds"][1]["a3"] == ["p3", "p2"]
    assert on_disk["versions"]["spot"].startswith("2.")
    assert on_disk["versions"]["pinocchio"].count(".") == 2


def test_summary_numbers_match_the_arrays(report_dir, synthetic):
    """Independent oracle: plain Python loops over the synthetic samples."""
    _, _, trace = synthetic
    out, _ = report_dir
    summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    assert len(summary["rounds"]) == 2
    assert [r["index"] for r in summary["rounds"]] == [0, 2]
    for k, r in enumerate(summary["rounds"]):
        samples = [s for s in range(trace.t.size) if trace.round[s] == k]
        assert r["samples"] == len(samples) == 200
        assert r["duration"] == pytest.approx(trace.t[samples[-1]] - trace.t[samples[0]])
        for i, a in enumerate(trace.agents):
            min_beta = min(float(trace.beta[s, i]) for s in samples)
            max_tau = max(math.sqrt(sum(x * x for x in trace.tau[a][s])) for s in samples)
            c_tilde = float(trace.c_hat[samples[-1], i]) - float(trace.c_true[i])
            assert r["min_beta"][a] == pytest.approx(min_beta, rel=1e-12)
            assert r["max_tau"][a] == pytest.approx(max_tau, rel=1e-12)
            assert r["c_tilde_final"][a] == pytest.approx(c_tilde, rel=1e-12)
        assert r["min_clearance"] == pytest.approx(0.25 + 0.1 * k)
        assert r["min_connectivity_margin"] == pytest.approx(1.5 - 0.2 * k)
        assert r["targets"] == trace.rounds[k].targets


def test_table_has_one_line_per_round_and_agent(report_dir):
    _, summary = report_dir
    lines = format_table(summary).splitlines()
    assert len(lines) == 2 + 2 * 3
    r1 = summary["rounds"][1]
    row = next(line for line in lines[2:] if " a3 " in line and "p3→p2" in line)
    assert f"{r1['min_beta']['a3']:.3e}" in row
    assert f"{r1['c_tilde_final']['a3']:+.4f}" in row


def test_trace_npz_round_trip(report_dir, synthetic):
    _, _, trace = synthetic
    out, _ = report_dir
    with np.load(out / "trace.npz") as z:
        keys = set(z.files)
    for key in (
        "t",
        "round",
        "c_hat",
        "beta",
        "gamma",
        "V",
        "link_center",
        "link_rotation",
        "link_semi_axes",
        "link_agent",
        "link_name",
        "q__a1",
        "dq__a2",
        "tau__a3",
    ):
        assert key in keys
    back = Trace.load(out / "trace.npz")
    np.testing.assert_array_equal(back.link_center, trace.link_center)
    assert back.rounds[1].targets == trace.rounds[1].targets


def gif_frames(path):
    with Image.open(path) as im:
        assert im.format == "GIF"
        frames = []
        for k in range(im.n_frames):
            im.seek(k)
            frames.append(np.asarray(im.convert("RGB")))
        return im.n_frames, frames


def test_animation_gif_frame_count(report_dir, tmp_path):
    out, _ = report_dir
    assert (out / "animation.gif").read_bytes()[:6] == b"GIF89a"
    n, frames = gif_frames(out / "animation.gif")
    assert n == 30  # 400 evenly spaced samples, max_frames = 30
    assert not np.array_equal(frames[0], frames[-1])  # the agents moved

    # Fewer samples than max_frames: one frame per sample (2 rounds × 12 samples).
    small = make_trace(per_round=12)
    p = write_animation(make_mission(), small, tmp_path / "small.gif", max_frames=100)
    assert gif_frames(p)[0] == 24


def test_frame_indices_evenly_spaced_in_time():
    t = np.concatenate([np.linspace(0, 1, 500), np.linspace(1.001, 10, 50)])  # dense, then sparse
    idx = frame_indices(t, 10)
    assert idx[0] == 0 and idx[-1] == t.size - 1
    targets = np.linspace(0, 10, 10)
    # Every chosen sample is the nearest sample to its instant (brute force).
    for k, target in zip(idx, targets, strict=True):
        assert abs(t[k] - target) == pytest.approx(np.min(np.abs(t - target)))


def test_ellipse_xy_is_the_shadow():
    """Support function of the returned ellipse = brute-force support of the projected
    ellipsoid surface (sampled densely), in random directions."""
    rng = np.random.default_rng(3)
    for _ in range(5):
        Q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        s = rng.uniform(0.2, 2.0, size=3)
        c = rng.normal(size=3)
        u = rng.normal(size=(20000, 3))
        u /= np.linalg.norm(u, axis=1, keepdims=True)
        pts = c + (u * s) @ Q.T
        cxy, w, h, ang = ellipse_xy(c, Q, s)
        np.testing.assert_allclose(cxy, c[:2])
        e1 = np.array([math.cos(math.radians(ang)), math.sin(math.radians(ang))])
        e2 = np.array([-e1[1], e1[0]])
        for phi in rng.uniform(0, 2 * math.pi, size=8):
            d = np.array([math.cos(phi), math.sin(phi)])
            brute = np.max((pts[:, :2] - c[:2]) @ d)
            mine = math.hypot(w / 2 * (d @ e1), h / 2 * (d @ e2))
            assert mine == pytest.approx(brute, rel=2e-3)


def test_refuses_a_foreign_directory(tmp_path, synthetic):
    mission, plan, trace = synthetic
    foreign = tmp_path / "mine"
    foreign.mkdir()
    (foreign / "notes.txt").write_text("keep me")
    (foreign / "summary.json").write_text('{"something": "else"}')
    before = {p.name: p.read_bytes() for p in foreign.iterdir()}
    with pytest.raises(LtlabsError, match=r"not empty and holds no summary\.json"):
        write_report(mission, plan, trace, foreign)
    assert {p.name: p.read_bytes() for p in foreign.iterdir()} == before
    a_file = tmp_path / "file"
    a_file.write_text("x")
    with pytest.raises(LtlabsError, match="not a directory"):
        prepare_out_dir(a_file)


def test_rewrites_its_own_directory_and_leaves_user_files(tmp_path):
    mission, plan = make_mission(), make_plan()
    out = tmp_path / "run"
    write_report(mission, plan, make_trace(per_round=20), out, max_frames=5)
    (out / "notes.txt").write_text("mine")
    trace = make_trace(per_round=20, seed=1)
    trace.violation = Violation("a2", 3.5, "connectivity", "a2–a1 at 8.01 m > d_con = 8")
    summary = write_report(mission, plan, trace, out, animation=False)
    assert summary["status"] == "violated"
    assert summary["violation"]["agent"] == "a2"
    assert (out / "notes.txt").read_text() == "mine"
    assert not (out / "animation.gif").exists()  # stale output of the previous run removed
    assert "animation.gif" not in summary["files"]
    assert json.loads((out / "summary.json").read_text())["violation"]["guarantee"] == (
        "connectivity"
    )


def test_a_plan_with_nothing_to_execute(tmp_path):
    """Every round idle: no samples; summary and trace only, no plots, status ok."""
    full = make_trace(per_round=5)
    empty = Trace(
        agents=full.agents,
        t=np.zeros(0),
        round=np.zeros(0, int),
        q={a: np.zeros((0, 3)) for a in full.agents},
        dq={a: np.zeros((0, 3)) for a in full.agents},
        tau={a: np.zeros((0, 3)) for a in full.agents},
        c_hat=np.zeros((0, 3)),
        c_true=full.c_true,
        beta=np.zeros((0, 3)),
        gamma=np.zeros((0, 3)),
        V=np.zeros(0),
        link_center=np.zeros((0, 6, 2)),
        link_rotation=np.zeros((0, 6, 2, 2)),
        link_semi_axes=full.link_semi_axes,
        link_agent=full.link_agent,
        link_name=full.link_name,
    )
    summary = write_report(make_mission(), make_plan(), empty, tmp_path / "idle")
    assert summary["status"] == "ok" and summary["rounds"] == []
    assert summary["files"] == ["summary.json", "trace.npz"]
    assert format_table(summary).count("\n") == 1  # header and rule only


def test_table_counts_clipped_torques_when_a_limit_clipped():
    mission, plan, trace = make_mission(), make_plan(), make_trace(per_round=10)
    from ltlabs.report import summary_dict

    plain = format_table(summary_dict(mission, plan, trace))
    assert "τ clipped" not in plain
    trace.rounds[1].tau_saturated = {"a1": 0, "a2": 17, "a3": 0}  # as the simulator records it
    summary = summary_dict(mission, plan, trace)
    assert summary["rounds"][1]["tau_saturated"] == {"a1": 0, "a2": 17, "a3": 0}
    lines = format_table(summary).splitlines()
    assert lines[0].rstrip().endswith("τ clipped")
    row = next(line for line in lines[2:] if " a2 " in line and "p1→p2" in line)
    assert row.rstrip().endswith(" 17")
    assert all(line.rstrip().endswith(" 0") for line in lines[2:] if line not in (row,))


def test_table_writes_absurd_torques_in_e_notation():
    from ltlabs.report import summary_dict

    summary = summary_dict(make_mission(), make_plan(), make_trace(per_round=10))
    summary["rounds"][0]["max_tau"]["a1"] = 6.466e18
    row = next(line for line in format_table(summary).splitlines() if " a1 " in line)
    assert " 6.466e+18 " in row
