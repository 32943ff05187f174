"""Drawings of an agent's Büchi automaton B_i and product T_i ⊗ B_i with the plan's lasso.

The plan gives each agent an ω-word: the labels of its regions, prefix then suffix forever
(``prefix[0]`` is the start region, read first: B&K Def. 4.62 as in :mod:`ltlabs.logic.product`).
Its *lasso* in the product is every product state and edge on an accepting run of B_i over that
word: the runs over the positions of the word (position, q) that reach a cycle through an
accepting state (nodes of the word graph from which a non-trivial SCC with an accepting node is
reachable, and reachable from the start). Büchi automata from Spot may be non-deterministic, so
the current automaton "state" at a plan round is a set (:meth:`ltlabs.logic.Buchi.states_after`
restricted to the lasso).

Layout, so that drawings compare across runs: Büchi states on a circle in state order; product
states on a grid, one column per region (in the spec's order) and one row per Büchi state. SVG
strings, no JavaScript needed to read them; the viewer highlights states through their ``id``.
Drawings are refused above :data:`MAX_STATES` / :data:`MAX_EDGES` (a drawing beyond is a hairball).
"""

from __future__ import annotations

import html
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ltlabs.abstraction.actions import planning_mission
from ltlabs.errors import LtlabsError

if TYPE_CHECKING:
    from ltlabs.logic.buchi import Buchi
    from ltlabs.spec.model import Mission


#: Largest automata drawn (states, edges); above, the drawing refuses with the size.
MAX_STATES = 150
MAX_EDGES = 900

LASSO = "#e4572e"


@dataclass
class Lasso:
    """An agent's plan word and its accepting runs in B_i.

    ``regions``: the word's regions (prefix, then one suffix cycle; position ``loop`` follows
    the last); ``nodes``: (position, q) on an accepting run; ``edges``: ((pos, q), (pos', q')).
    """

    regions: list[str]
    loop: int
    nodes: set[tuple[int, int]]
    edges: set[tuple[tuple[int, int], tuple[int, int]]]

    def states_at(self, pos: int) -> list[int]:
        """Büchi states of the accepting runs at word position ``pos`` (wrapped into the cycle)."""
        pos = self.position(pos)
        return sorted(q for p, q in self.nodes if p == pos)

    def position(self, pos: int) -> int:
        n = len(self.regions)
        if pos < n:
            return pos
        cyc = n - self.loop
        return self.loop + (pos - self.loop) % cyc


def plan_word(agent_plan: dict[str, Any]) -> tuple[list[str], int]:
    """(regions, loop) of a plan dict ``{"prefix": [...], "suffix": [...]}``: the word is
    ``prefix + suffix`` with the cycle starting at ``len(prefix)``."""
    prefix, suffix = list(agent_plan["prefix"]), list(agent_plan["suffix"])
    return prefix + suffix, len(prefix)


def lasso_of(buchi: Buchi, letters: list[frozenset[str]], loop: int) -> Lasso:
    """The accepting runs of ``buchi`` over the lasso word ``letters[:loop] (letters[loop:])^ω``.

    The word graph's strongly connected components come from scipy's csgraph (loaded with the
    planner already; networkx cost 0.2–0.5 s of start-up for this one call)."""
    n = len(letters)
    delta = buchi.delta(letters)  # (Q, n, Q)
    # node (p, q): at word position p with q ∈ Büchi states after reading letter p, the pairing
    # of the product's states (region of position p, q); every node is reachable from the start
    start = [(0, int(q)) for q in np.flatnonzero(delta[int(buchi.init), 0]).tolist()]
    index = {v: i for i, v in enumerate(start)}
    nodes = list(start)
    edges: set[tuple[int, int]] = set()
    stack = list(start)
    while stack:
        p, q = stack.pop()
        nxt = p + 1 if p + 1 < n else loop
        for q2 in np.flatnonzero(delta[q, nxt]).tolist():
            v = (nxt, int(q2))
            if v not in index:
                index[v] = len(nodes)
                nodes.append(v)
                stack.append(v)
            edges.add((index[(p, q)], index[v]))
    good = _accepting_cycles(nodes, edges, buchi.accepting)
    # every node from which an accepting cycle is reachable: backwards from the cycles
    into: dict[int, list[int]] = {}
    for a, b in edges:
        into.setdefault(b, []).append(a)
    keep = set(good)
    back = list(good)
    while back:
        for a in into.get(back.pop(), []):
            if a not in keep:
                keep.add(a)
                back.append(a)
    return Lasso(
        regions=[],
        loop=loop,
        nodes={nodes[i] for i in keep},
        edges={(nodes[a], nodes[b]) for a, b in edges if a in keep and b in keep},
    )


def _accepting_cycles(
    nodes: list[tuple[int, int]], edges: set[tuple[int, int]], accepting: np.ndarray
) -> set[int]:
    """Indices of the nodes in a non-trivial strongly connected component (one with an edge)
    that holds an accepting Büchi state."""
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import connected_components

    if not edges:
        return set()
    a, b = np.array(sorted(edges)).T
    g = csr_matrix((np.ones(a.size), (a, b)), shape=(len(nodes), len(nodes)))
    _, comp = connected_components(g, directed=True, connection="strong")
    size = np.bincount(comp, minlength=len(nodes))
    nontrivial = size[comp] > 1
    nontrivial[a[a == b]] = True  # a self-loop
    ok = np.zeros(int(comp.max()) + 1, dtype=bool)
    for i, (_, q) in enumerate(nodes):
        if nontrivial[i] and accepting[q]:
            ok[comp[i]] = True
    return {int(i) for i in np.flatnonzero(ok[comp] & nontrivial)}


def agent_lasso(mission: Mission, agent: str, agent_plan: dict[str, Any], buchi: Buchi) -> Lasso:
    """The lasso of ``agent``'s plan word in its own B_i (labels of the agent's regions)."""
    regions, loop = plan_word(agent_plan)
    letters = [frozenset(mission.region(r).labels) & set(buchi.aps) for r in regions]
    out = lasso_of(buchi, letters, loop)
    out.regions = regions
    return out


def team_lasso(mission: Mission, plan: dict[str, Any], buchi: Buchi) -> Lasso:
    """The lasso of the team word (propositions ``agent.label``) in the team task's automaton."""
    agents = list(plan["agents"])
    words = {a: plan_word(plan["agents"][a]) for a in agents}
    n = max(len(w) for w, _ in words.values())
    loop = max(lp for _, lp in words.values())
    letters, regions = [], []
    for p in range(n):
        true = set()
        joint = []
        for a in agents:
            w, lp = words[a]
            r = w[p] if p < len(w) else w[lp + (p - lp) % (len(w) - lp)]
            joint.append(r)
            true |= {f"{a}.{lab}" for lab in mission.region(r).labels}
        letters.append(frozenset(true) & set(buchi.aps))
        regions.append(",".join(joint))
    out = lasso_of(buchi, letters, loop)
    out.regions = regions
    return out


def _refuse(what: str, states: int, edges: int) -> None:
    if states > MAX_STATES or edges > MAX_EDGES:
        raise LtlabsError(
            f"{what} has {states:,} states and {edges:,} edges; a drawing is readable up to "
            f"{MAX_STATES} states and {MAX_EDGES} edges (ltlabs.report.automata.MAX_STATES, "
            f"MAX_EDGES): use --format dot or hoa"
        )


def _esc(text: str) -> str:
    return html.escape(str(text), quote=True)


def _arrow_defs() -> str:
    def marker(name: str, fill: str) -> str:
        return (
            f'<marker id="{name}" viewBox="0 0 10 10" refX="9" refY="5" markerWidth="9" '
            'markerHeight="9" markerUnits="userSpaceOnUse" orient="auto-start-reverse">'
            f'<path d="M0,0L10,5L0,10z" fill="{fill}"/></marker>'
        )

    return "<defs>" + marker("ah", "#555") + marker("ahl", LASSO) + "</defs>"


def _edge_path(
    x1: float, y1: float, x2: float, y2: float, r: float, bend: float = 0.0
) -> tuple[str, float, float]:
    """An SVG path from circle (x1, y1) to circle (x2, y2) of radius r, bent sideways by
    ``bend`` (px); a self loop when both are the same. Returns (d, label x, label y)."""
    if (x1, y1) == (x2, y2):
        d = (
            f"M{x1 - 0.5 * r:.1f},{y1 - 0.85 * r:.1f} "
            f"C{x1 - 1.6 * r:.1f},{y1 - 2.8 * r:.1f} {x1 + 1.6 * r:.1f},{y1 - 2.8 * r:.1f} "
            f"{x1 + 0.5 * r:.1f},{y1 - 0.85 * r:.1f}"
        )
        return d, x1 + 1.2 * r + 16, y1 - 1.9 * r  # beside the loop, off the edges above
    dx, dy = x2 - x1, y2 - y1
    L = math.hypot(dx, dy)
    ux, uy = dx / L, dy / L
    mx, my = (x1 + x2) / 2 - uy * bend, (y1 + y2) / 2 + ux * bend

    # start and end on the circles, towards the control point
    def toward(x: float, y: float, tx: float, ty: float) -> tuple[float, float]:
        vx, vy = tx - x, ty - y
        n = math.hypot(vx, vy) or 1.0
        return x + r * vx / n, y + r * vy / n

    sx, sy = toward(x1, y1, mx, my)
    ex, ey = toward(x2, y2, mx, my)
    # the label on the curve a third of the way from its source (B(1/3)): edges that cross in
    # the middle of the circle keep their labels apart, each near the state it leaves
    t = 1.0 / 3.0
    lx = (1 - t) ** 2 * sx + 2 * t * (1 - t) * mx + t * t * ex
    ly = (1 - t) ** 2 * sy + 2 * t * (1 - t) * my + t * t * ey
    return f"M{sx:.1f},{sy:.1f} Q{mx:.1f},{my:.1f} {ex:.1f},{ey:.1f}", lx, ly


def _state_svg(
    sid: str,
    x: float,
    y: float,
    r: float,
    text: str,
    accepting: bool,
    initial: bool,
    title: str,
    cls: str = "st",
) -> str:
    ring = (
        f'<circle cx="{x:.1f}" cy="{y:.1f}" r="{r - 3:.1f}" fill="none" stroke="#333"/>'
        if accepting
        else ""
    )
    arrow = (
        f'<path d="M{x - r - 18:.1f},{y:.1f} L{x - r - 1:.1f},{y:.1f}" stroke="#333" '
        'marker-end="url(#ah)"/>'
        if initial
        else ""
    )
    return (
        f'<g class="{cls}" id="{_esc(sid)}"><title>{_esc(title)}</title>{arrow}'
        f'<circle cx="{x:.1f}" cy="{y:.1f}" r="{r:.1f}" fill="#fff" stroke="#333"/>{ring}'
        f'<text x="{x:.1f}" y="{y + 4:.1f}" text-anchor="middle" font-size="11">{_esc(text)}'
        "</text></g>"
    )


def buchi_svg(buchi: Buchi, *, lasso: Lasso | None = None, prefix: str = "b") -> str:
    """B as SVG: states ``id="{prefix}-q{k}"`` on a circle, edges with their guards; states and
    edges on the lasso's runs drawn in the lasso colour.

    Raises
    ------
    LtlabsError
        above :data:`MAX_STATES` states or :data:`MAX_EDGES` edges.
    """
    edges = buchi.edges()
    nq = buchi.num_states
    _refuse(f"the Büchi automaton of {buchi.formula!r}", nq, len(edges))
    r = 16.0
    # room for the guards: about 130 px of circumference per state, at least 75 px radius
    R = 0.0 if nq == 1 else max(75.0, nq * 130.0 / (2 * math.pi))
    W = 2 * R + 220
    H = 2 * R + 120
    cx, cy = W / 2, H / 2 + 10
    pos = {
        q: (
            cx + R * math.cos(2 * math.pi * q / nq - math.pi / 2),
            cy + R * math.sin(2 * math.pi * q / nq - math.pi / 2),
        )
        for q in range(nq)
    }
    on = {(a[1], b[1]) for a, b in lasso.edges} if lasso else set()
    if lasso:  # reading the first letter from q0 (the product's initial states)
        on |= {(int(buchi.init), q) for p, q in lasso.nodes if p == 0}
    parts = [
        f'<svg xmlns="http://www.w3.org/2000/svg" class="automaton" width="{W:.0f}" '
        f'height="{H:.0f}" viewBox="0 0 {W:.0f} {H:.0f}">',
        _arrow_defs(),
    ]
    pairs = {(s, d) for s, _, d in edges}
    for s, guard, d in edges:
        bend = 26.0 if (d, s) in pairs and s != d else 0.0
        parts.append(_guarded_edge_svg(s, guard, d, _edge_path(*pos[s], *pos[d], r, bend), on))
    for q in range(nq):
        x, y = pos[q]
        parts.append(
            _state_svg(
                f"{prefix}-q{q}",
                x,
                y,
                r,
                f"q{q}",
                bool(buchi.accepting[q]),
                q == buchi.init,
                f"q{q}" + (" (accepting)" if buchi.accepting[q] else ""),
            )
        )
    parts.append("</svg>")
    return "".join(parts)


def _guarded_edge_svg(
    s: int, guard: str, d: int, path: tuple[str, float, float], on: set[tuple[int, int]]
) -> str:
    """One Büchi edge s → d with its guard as label (the lasso colour when (s, d) is on it)."""
    d_attr, lx, ly = path
    hot = (s, d) in on
    color = LASSO if hot else "#555"
    return (
        f'<g class="edge{" lasso" if hot else ""}"><title>q{s} → q{d}: {_esc(guard)}</title>'
        f'<path d="{d_attr}" fill="none" '
        f'stroke="{color}" stroke-width="{2.2 if hot else 1}" '
        f'marker-end="url(#{"ahl" if hot else "ah"})"/>'
        f'<text x="{lx:.1f}" y="{ly - 3:.1f}" text-anchor="middle" font-size="9" '
        f'fill="#226">{_esc(guard if len(guard) <= 28 else guard[:26] + "…")}</text></g>'
    )


def _lasso_in_product(prod: Any, lasso: Lasso | None) -> tuple[set[int], set[tuple[int, int]]]:
    """The product states and edges of the lasso's runs (both empty without a lasso)."""
    hot_states: set[int] = set()
    hot_edges: set[tuple[int, int]] = set()
    if lasso is None:
        return hot_states, hot_edges
    n = prod.num_states
    key = {(prod.system.name(int(prod.state_sys[s])), int(prod.state_q[s])): s for s in range(n)}
    for p, q in lasso.nodes:
        hit = key.get((lasso.regions[p], q))
        if hit is not None:
            hot_states.add(hit)
    for (p, q), (p2, q2) in lasso.edges:
        a, b = key.get((lasso.regions[p], q)), key.get((lasso.regions[p2], q2))
        if a is not None and b is not None:
            hot_edges.add((a, b))
    return hot_states, hot_edges


def product_svg(prod: Any, *, lasso: Lasso | None = None, prefix: str = "p") -> str:
    """T ⊗ B as SVG on a grid (column: region, row: Büchi state); states
    ``id="{prefix}-{region}-q{k}"``; the lasso's states and edges in the lasso colour.

    Raises
    ------
    LtlabsError
        above :data:`MAX_STATES` states or :data:`MAX_EDGES` edges.
    """
    n, m = prod.num_states, prod.num_edges
    _refuse("the product automaton", n, m)
    names = list(prod.system.region_names)
    qs = sorted({int(q) for q in prod.state_q})
    r = 17.0
    dx, dy = 96.0, 70.0
    W = 80 + dx * len(names)
    H = 70 + dy * len(qs)
    pos = {}
    for s in range(n):
        col = names.index(prod.system.name(int(prod.state_sys[s])))
        row = qs.index(int(prod.state_q[s]))
        pos[s] = (60 + dx * col, 60 + dy * row)
    hot_states, hot_edges = _lasso_in_product(prod, lasso)
    parts = [
        f'<svg xmlns="http://www.w3.org/2000/svg" class="automaton" width="{W:.0f}" '
        f'height="{H:.0f}" viewBox="0 0 {W:.0f} {H:.0f}">',
        _arrow_defs(),
    ]
    parts += [
        f'<text x="{60 + dx * k:.0f}" y="18" text-anchor="middle" font-size="11" '
        f'font-weight="bold">{_esc(name)}</text>'
        for k, name in enumerate(names)
    ]
    parts += [
        f'<text x="8" y="{64 + dy * k:.0f}" font-size="11">q{q}</text>' for k, q in enumerate(qs)
    ]
    pairs = set(zip(prod.src.tolist(), prod.dst.tolist(), strict=True))
    # lasso edges last, so they are drawn on top
    order = sorted(pairs, key=lambda e: e in hot_edges)
    for a, b in order:
        bend = 14.0 if (b, a) in pairs and a != b else 6.0 if a != b else 0.0
        path, _, _ = _edge_path(*pos[a], *pos[b], r, bend)
        hot = (a, b) in hot_edges
        parts.append(
            f'<path class="edge{" lasso" if hot else ""}" d="{path}" fill="none" '
            f'stroke="{LASSO if hot else "#999"}" stroke-width="{2.4 if hot else 0.8}" '
            f'marker-end="url(#{"ahl" if hot else "ah"})"/>'
        )
    parts += _product_states_svg(prod, pos, r, prefix, hot_states)
    parts.append("</svg>")
    return "".join(parts)


def _product_states_svg(
    prod: Any, pos: dict[int, tuple[float, float]], r: float, prefix: str, hot: set[int]
) -> list[str]:
    """The product's states as circles, ``id="{prefix}-{region}-q{k}"``, the lasso's (``hot``)
    in the lasso class."""
    initial = set(prod.initial.tolist())
    out = []
    for s in range(prod.num_states):
        x, y = pos[s]
        reg, q = prod.system.name(int(prod.state_sys[s])), int(prod.state_q[s])
        out.append(
            _state_svg(
                f"{prefix}-{reg}-q{q}",
                x,
                y,
                r,
                f"q{q}",
                bool(prod.accepting[s]),
                s in initial,
                f"({reg}, q{q})" + (" accepting" if prod.accepting[s] else ""),
                cls="st lasso" if s in hot else "st",
            )
        )
    return out


PAGE_CSS = """
body{font:13px system-ui,sans-serif;margin:16px;color:#222}
h1{font-size:18px} h2{font-size:15px;margin-top:22px}
.st.lasso>circle:first-of-type{fill:#fde3da;stroke:#e4572e;stroke-width:2}
.st.cur>circle:first-of-type{fill:#ffd24d;stroke:#b07000;stroke-width:3}
svg.automaton{border:1px solid #ddd;background:#fcfcfc;max-width:100%;height:auto}
.note{color:#555}
"""


def product_page(mission: Mission, agents: list[str], plan: dict[str, Any]) -> str:
    """``ltlabs product SPEC --format html``: one page with each agent's B_i and T_i ⊗ B_i, the
    plan's lasso highlighted (see the module docstring). Self-contained, no script.

    Raises
    ------
    LtlabsError
        when an automaton is above the drawable size (:func:`buchi_svg`, :func:`product_svg`).
    """
    from ltlabs.abstraction import transition_system
    from ltlabs.logic import product, translate
    from ltlabs.planning import d_bars_of

    d_bars = d_bars_of(mission)
    body = [f"<h1>{_esc(mission.name)}: automata and the plan's lasso</h1>"]
    body.append(
        '<p class="note">Orange: the product states and edges on accepting runs of B_i over the '
        "agent's plan word (prefix, then the suffix forever). Double circle: accepting; arrow "
        "from the left: initial. Grid: one column per region, one row per Büchi state.</p>"
    )
    for a in agents:
        task = mission.agent(a).task or "true"
        b = translate(task, location=f"agents.{a}.task")
        ts = transition_system(planning_mission(mission), a, d_bar=d_bars[a])  # action sites
        p = product(ts, b)
        lasso = agent_lasso(mission, a, plan["agents"][a], b)
        word = " ".join(lasso.regions[: lasso.loop]) + " (" + " ".join(lasso.regions[lasso.loop :])
        body.append(f"<h2>agent {_esc(a)}: task {_esc(task)}</h2>")
        body.append(f'<p class="note">plan word: {_esc(word)})<sup>ω</sup></p>')
        body.append(f"<h3>Büchi automaton B_{_esc(a)} ({b.num_states} states)</h3>")
        body.append(buchi_svg(b, lasso=lasso, prefix=f"b-{a}"))
        body.append(
            f"<h3>product T_{_esc(a)} ⊗ B_{_esc(a)} ({p.num_states} states, "
            f"{p.num_edges} edges)</h3>"
        )
        body.append(product_svg(p, lasso=lasso, prefix=f"p-{a}"))
    return (
        '<!DOCTYPE html><html lang="en"><head><meta charset="utf-8">'
        f"<title>{_esc(mission.name)}: automata</title><style>{PAGE_CSS}</style></head><body>"
        + "".join(body)
        + "</body></html>\n"
    )


def product_html(mission: Mission, agent: str | None = None) -> str:
    """The page of ``ltlabs product SPEC --format html [--agent A]``: plans the mission, then
    :func:`product_page` for agent A, or every agent with a task.

    Raises
    ------
    LtlabsError
        no agent of that name, no agent with a task, no plan, or an automaton too large to draw.
    """
    from ltlabs.planning import plan_mission
    from ltlabs.report.summary import plan_dict

    if agent is not None and agent not in mission.agent_names:
        names = ", ".join(mission.agent_names)
        raise LtlabsError(f"--agent: no agent named {agent!r} (agents: {names})")
    agents = [agent] if agent else [a for a in mission.agent_names if mission.agent(a).task]
    if not agents:
        raise LtlabsError("the spec has no agent task to draw; name an agent with --agent A")
    plan = plan_dict(plan_mission(mission))
    return product_page(mission, agents, plan)
