"""LTL → Büchi automata with Spot.

Every task is translated by ``spot.translate(f, "Buchi", "sbacc")``: a *state-based* Büchi
automaton (one acceptance set, on states). State-based acceptance makes the accepting product
states a plain set, so an optimal lasso is "the cheapest way to reach an accepting product state
s plus the cheapest cycle through s" (:mod:`ltlabs.planning`). Spot marks a state accepting by
putting the mark on all of its outgoing edges; ``state_is_accepting`` reads it.

A coupled group of agents is planned against one automaton for the conjunction of the agents'
tasks (each over propositions renamed ``agent.label``) and the team task. Spot translates the
conjunction to a transition-based *generalized* Büchi automaton, one acceptance set per
``GF`` obligation, and degeneralizes it (a counter over the sets) into the state-based automaton
returned here. That is what makes "a1 visits π1 infinitely often and a2 visits π2 infinitely
often" plannable when the two can never happen in the same round. Translating the conjunction
is much smaller than ``spot.product`` of the per-agent automata followed by
``spot.degeneralize``: 11 against 1,021 states for five agents each with ``GF p & GF q``.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt
import spot
from spot import buddy

from ltlabs.errors import LtlabsError, SpecError

if TYPE_CHECKING:  # multiprocessing costs ≈ 10 ms of start-up; small formulas need no child
    from multiprocessing.connection import Connection

#: Formulas up to this length (``spot.length``) and this many propositions are translated in
#: process; larger ones in a forked child process that is stopped after ``time_limit`` seconds
#: (Spot's translator cannot be interrupted from Python).
IN_PROCESS_LENGTH = 60
IN_PROCESS_APS = 10
#: Default time limit of one translation, seconds.
TRANSLATE_TIME_LIMIT = 30.0


def parse_formula(text: str, *, location: str = "task", source: str | None = None) -> spot.formula:
    """The formula, parsed by the spec's parser (:func:`ltlabs.spec.ltl.parse_ltl`, the one LTL
    parser); a syntax error becomes a :class:`SpecError` with Spot's caret text."""
    from ltlabs.spec.ltl import LtlSyntaxError, parse_ltl

    try:
        return parse_ltl(text)
    except LtlSyntaxError as exc:
        raise SpecError(location, f"LTL syntax error:\n{exc.caret}", source=source) from None


def rename_aps(formula: spot.formula, prefix: str) -> spot.formula:
    """The formula with every atomic proposition ``p`` renamed ``prefix.p``.

    >>> str(rename_aps(spot.formula("G(pi1 -> F pi2)"), "a1"))
    'G(a1.pi1 -> Fa1.pi2)'
    """

    def ren(f: spot.formula) -> spot.formula:
        if f.kind() == spot.op_ap:
            return spot.formula.ap(f"{prefix}.{f.ap_name()}")
        return f.map(ren)

    return ren(formula)


@dataclass(eq=False)
class Buchi:
    """A state-based Büchi automaton B = (Q, 2^AP, δ, q0, F) wrapping Spot's ``twa_graph``.

    ``accepting[q]`` says whether q ∈ F. :meth:`delta` evaluates δ on label sets.
    """

    formula: str
    aut: spot.twa_graph
    aps: tuple[str, ...]
    init: int
    accepting: npt.NDArray[np.bool_]

    @property
    def num_states(self) -> int:
        return int(self.aut.num_states())

    def valuation_bdd(self, labels: Iterable[str]) -> buddy.bdd:
        """The BDD of the full valuation of :attr:`aps` in which exactly ``labels`` hold."""
        d = self.aut.get_dict()
        true = set(labels)
        v = buddy.bddtrue
        for p in self.aps:
            var = d.varnum(spot.formula.ap(p))
            v &= buddy.bdd_ithvar(var) if p in true else buddy.bdd_nithvar(var)
        return v

    def delta(self, valuations: Sequence[Iterable[str]]) -> npt.NDArray[np.bool_]:
        """δ as a (Q, Λ, Q) bool array: ``[q, l, q']`` iff q' ∈ δ(q, valuations[l]).

        The valuation BDD is built once per label set and tested against each edge guard with
        ``cond & val != bddfalse``: Q·Λ·(edges per state) BDD conjunctions, independent of how
        many regions share a label set.
        """
        q = self.num_states
        out = np.zeros((q, len(valuations), q), dtype=bool)
        vals = [self.valuation_bdd(v) for v in valuations]
        for s in range(q):
            for e in self.aut.out(s):
                for li, v in enumerate(vals):
                    if (e.cond & v) != buddy.bddfalse:
                        out[s, li, e.dst] = True
        return out

    def _letter_set(self, labels: Iterable[str], ignore_unknown: bool, where: str) -> set[str]:
        """``labels`` as a set of propositions, checked: a string is refused (it would be read
        character by character), and so is a proposition outside :attr:`aps` unless
        ``ignore_unknown`` (a region label the formula does not mention)."""
        if isinstance(labels, (str, bytes)) or not isinstance(labels, Iterable):
            raise TypeError(
                f"{where}: a letter is a set of propositions (e.g. {{'pi1'}}, or set() for none), "
                f"got {labels!r}; a word is a sequence of such sets, one per region visited"
            )
        true = set(labels)
        bad = [p for p in true if not isinstance(p, str)]
        if bad:
            raise TypeError(f"{where}: propositions are strings, got {bad[0]!r} in {labels!r}")
        unknown = sorted(true - set(self.aps))
        if unknown and not ignore_unknown:
            raise ValueError(
                f"{where}: proposition{'s' if len(unknown) > 1 else ''} "
                f"{', '.join(map(repr, unknown))} not in the automaton's alphabet "
                f"({', '.join(self.aps) or 'none'}) of {self.formula!r}; pass "
                f"ignore_unknown=True to drop labels the formula does not mention"
            )
        return true

    def _word(
        self, word: Iterable[Iterable[str]], ignore_unknown: bool, where: str
    ) -> list[set[str]]:
        if isinstance(word, (str, bytes)) or not isinstance(word, Iterable):
            raise TypeError(
                f"{where}: a word is a sequence of letters (sets of propositions, e.g. "
                f"[{{'pi1'}}, set()]), got {word!r}; for region names, map them to their labels "
                f"first (mission.region(name).labels)"
            )
        return [self._letter_set(x, ignore_unknown, f"{where}[{n}]") for n, x in enumerate(word)]

    def states_after(
        self, letters: Iterable[Iterable[str]], *, ignore_unknown: bool = False
    ) -> npt.NDArray[np.bool_]:
        """Bool mask over Q: the states reachable from q0 reading ``letters`` (label sets), in
        order. The first letter is the start region's label (B&K Def. 4.62, as in
        :mod:`ltlabs.logic.product`); an all-false mask means no run survives the word. Letters
        are checked as in :meth:`accepts`.

        >>> b = translate("a U b")
        >>> bool(b.states_after([{"a"}, {"a"}]).any()), bool(b.states_after([set()]).any())
        (True, False)
        """
        word = self._word(letters, ignore_unknown, "states_after: letters")
        mask = self.initial_states()
        for letter in word:
            mask = self._step(mask, letter)
        return mask

    def initial_states(self) -> npt.NDArray[np.bool_]:
        """Bool mask over Q of {q0} (all false for an automaton without states)."""
        mask = np.zeros(self.num_states, dtype=bool)
        if self.num_states:
            mask[self.init] = True
        return mask

    def step(
        self, states: npt.NDArray[np.bool_], labels: Iterable[str], *, ignore_unknown: bool = False
    ) -> npt.NDArray[np.bool_]:
        """Bool mask over Q: the successors of the ``states`` mask on one letter (a label set,
        checked as in :meth:`accepts`); a run letter by letter, as :meth:`states_after` does.

        >>> b = translate("a U b")
        >>> b.step(b.initial_states(), {"b"}).any(), b.step(b.initial_states(), set()).any()
        (np.True_, np.False_)
        """
        return self._step(states, self._letter_set(labels, ignore_unknown, "step: labels"))

    def _step(self, states: npt.NDArray[np.bool_], true: set[str]) -> npt.NDArray[np.bool_]:
        v = self.valuation_bdd(true)
        out = np.zeros(self.num_states, dtype=bool)
        for s in np.flatnonzero(states):
            for e in self.aut.out(int(s)):
                if (e.cond & v) != buddy.bddfalse:
                    out[e.dst] = True
        return out

    def without_dead_states(self) -> Buchi:
        """The same language on the automaton trimmed of the states from which no accepting run
        exists (Spot's ``purge_dead_states``): a run with no state left has read a bad prefix."""
        aut = spot.make_twa_graph(self.aut, spot.twa_prop_set.all())
        aut.purge_dead_states()
        acc = np.array([aut.state_is_accepting(s) for s in range(aut.num_states())], dtype=bool)
        return Buchi(self.formula, aut, self.aps, aut.get_init_state_number(), acc)

    def letter(self, labels: Iterable[str], *, ignore_unknown: bool = False) -> str:
        """The full valuation of :attr:`aps` in which exactly ``labels`` hold, as a Spot formula
        string (``"1"`` without propositions).

        >>> b = translate("GF pi1 & GF pi2")
        >>> b.letter({"pi2"})
        '!pi1 & pi2'
        >>> b.letter("pi2")
        Traceback (most recent call last):
        ...
        TypeError: letter: a letter is a set of propositions (e.g. {'pi1'}, ... got 'pi2'; ...
        """
        true = self._letter_set(labels, ignore_unknown, "letter")
        lits = [spot.formula.ap(p) for p in self.aps]
        f = spot.formula.And([a if a.ap_name() in true else spot.formula.Not(a) for a in lits])
        return str(f)

    def accepts(
        self,
        prefix: Sequence[Iterable[str]],
        cycle: Sequence[Iterable[str]],
        *,
        start: int | None = None,
        ignore_unknown: bool = False,
    ) -> bool:
        """Whether the ω-word prefix · cycle^ω (label sets) is accepted from state ``start``
        (default q0): Spot's ``parse_word(...).as_automaton()`` intersected with the automaton.

        A word is a sequence of letters, each a set of propositions: a string (a region name, or
        a plan's list of region names) is refused with a :class:`TypeError`, and a proposition
        outside :attr:`aps` with a :class:`ValueError` unless ``ignore_unknown`` (then dropped,
        as labels the formula does not mention are).

        >>> b = translate("GF a & GF b")
        >>> b.accepts([{"a"}], [{"b"}, {"a"}]), b.accepts([{"a"}], [{"a"}])
        (True, False)
        >>> b.accepts([{"a", "dock"}], [{"b"}, {"a"}], ignore_unknown=True)
        True
        """
        pre_w = self._word(prefix, ignore_unknown, "accepts: prefix")
        cyc_w = self._word(cycle, ignore_unknown, "accepts: cycle")
        if not cyc_w:
            raise ValueError("an ω-word needs a non-empty cycle")
        pre = "; ".join(self.letter(x, ignore_unknown=True) for x in pre_w)
        cyc = "cycle{" + "; ".join(self.letter(x, ignore_unknown=True) for x in cyc_w) + "}"
        word = spot.parse_word(f"{pre}; {cyc}" if pre else cyc, self.aut.get_dict())
        aut = self.aut
        if start is not None and start != self.init:
            aut = spot.make_twa_graph(self.aut, spot.twa_prop_set.all())
            aut.set_init_state(int(start))
        return bool(aut.intersects(word.as_automaton()))

    def edges(self) -> list[tuple[int, str, int]]:
        """(src, guard as a formula string, dst) for every edge."""
        d = self.aut.get_dict()
        return [
            (e.src, spot.bdd_format_formula(d, e.cond), e.dst)
            for s in range(self.num_states)
            for e in self.aut.out(s)
        ]


def _translate_child(
    text: str, options: tuple[str, ...], conn: Connection
) -> None:  # pragma: no cover (runs in the child)
    aut = spot.translate(spot.formula(text), *options)
    conn.send(aut.to_str("hoa"))
    conn.close()


def translate_in_child(
    f: spot.formula, options: tuple[str, ...], time_limit: float, location: str, too_slow: str
) -> spot.twa_graph:
    """``spot.translate(f, *options)`` in a forked child, killed after ``time_limit`` seconds:
    then an :class:`LtlabsError` ``"{location}: {too_slow}"`` (the caller says what was
    translated and what to do); one that dies (out of memory) is an error too."""
    import multiprocessing

    ctx = multiprocessing.get_context("fork")
    recv, send = ctx.Pipe(duplex=False)
    child = ctx.Process(target=_translate_child, args=(str(f), options, send), daemon=True)
    child.start()
    send.close()
    try:
        if not recv.poll(time_limit):
            raise LtlabsError(f"{location}: {too_slow}")
        hoa = recv.recv()
    except EOFError:
        raise LtlabsError(f"{location}: Spot's translation failed (out of memory?)") from None
    finally:
        if child.is_alive():
            child.kill()
        child.join()
        recv.close()
    return spot.automaton(hoa)


def _spot_translate(
    f: spot.formula, time_limit: float | None, location: str, source: str | None
) -> spot.twa_graph:
    """``spot.translate(f, "Buchi", "sbacc")``, in a forked child under ``time_limit`` seconds
    when the formula is large (:data:`IN_PROCESS_LENGTH`, :data:`IN_PROCESS_APS`)."""
    n_aps = len(spot.atomic_prop_collect(f))
    if time_limit is None or (spot.length(f) <= IN_PROCESS_LENGTH and n_aps <= IN_PROCESS_APS):
        return spot.translate(f, "Buchi", "sbacc")
    text = str(f)
    short = text if len(text) <= 200 else text[:200] + " …"
    return translate_in_child(
        f,
        ("Buchi", "sbacc"),
        time_limit,
        location,
        f"Spot's translation of the formula ({spot.length(f)} operators, "
        f"{n_aps} propositions) did not finish within {time_limit:g} s "
        f"(planner.time_limit / --time-limit): {short}; split the task into smaller "
        f"formulas (fewer propositions, fewer nested operators)",
    )


def translate(
    formula: str | spot.formula,
    *,
    location: str = "task",
    source: str | None = None,
    aps: Iterable[str] = (),
    time_limit: float | None = TRANSLATE_TIME_LIMIT,
) -> Buchi:
    """Translate an LTL formula (a string in Spot syntax, or a ``spot.formula``) to a state-based
    Büchi automaton.

    ``aps`` adds propositions to the automaton's alphabet (a proposition the formula does not
    mention does not change δ; listing it keeps exported products over one alphabet).
    ``time_limit`` (seconds, None: none) bounds the translation of a large formula: past it an
    :class:`~ltlabs.errors.LtlabsError` names the formula and suggests a smaller one.

    >>> b = translate("F pi2")
    >>> b.num_states, b.aps, b.accepting.tolist()
    (2, ('pi2',), [True, False])
    >>> b.delta([set(), {"pi2"}])[b.init].astype(int).tolist()   # rows: label sets, cols: q'
    [[0, 1], [1, 0]]
    """
    f = (
        parse_formula(formula, location=location, source=source)
        if isinstance(formula, str)
        else formula
    )
    aut = _spot_translate(f, time_limit, location, source)
    for p in aps:
        aut.register_ap(p)
    # ap_name, not str: str quotes names Spot would read as operators ("Garage" → '"Garage"')
    names = tuple(p.ap_name() for p in aut.ap())
    acc = np.array([aut.state_is_accepting(s) for s in range(aut.num_states())], dtype=bool)
    return Buchi(str(f), aut, names, aut.get_init_state_number(), acc)
