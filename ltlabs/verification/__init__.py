"""The executed run checked against the spec's LTL tasks by Spot.

From a :class:`~ltlabs.sim.trace.Trace`: each agent's executed region word (Definition 1
membership at every sample, the transit between regions as its own letter), the team's joint
word, and Spot's decision whether the executed prefix followed by the executed suffix cycle
forever satisfies each agent's task and the team's specification (every agent task and the team
task). See :mod:`ltlabs.verification.words` and :mod:`ltlabs.verification.check`.
"""

from ltlabs.verification.check import verify_trace
from ltlabs.verification.verdict import Verdict
from ltlabs.verification.words import TRANSIT, ExecutedWord, executed_letters, executed_word

__all__ = [
    "TRANSIT",
    "ExecutedWord",
    "Verdict",
    "executed_letters",
    "executed_word",
    "verify_trace",
]
