"""Text that a user wrote (the mission's name) shown in a figure: plain and short.

matplotlib reads a pair of ``$`` as mathtext (``'swap of $a_1_2$ arms'`` raised ValueError after
the whole simulation) and lays out whatever length it is given (an 8 kB name made a 545×2968 px
workspace.png that was mostly title, an 800 kB one ran past 120 s). :func:`title_text` is used at
every figure title that shows the name.
"""

from __future__ import annotations

import re

__all__ = ["MAX_TITLE_NAME", "title_text"]

#: Most characters of a name shown in a figure title; a longer one is cut and ends in "…"
#: (summary.json keeps the whole name).
MAX_TITLE_NAME = 80

_CONTROL = re.compile(r"[\x00-\x1f\x7f-\x9f]+")


def title_text(name: str, limit: int = MAX_TITLE_NAME) -> str:
    r"""``name`` as plain text for a matplotlib title: control characters (newlines, tabs) as one
    space, at most ``limit`` characters (cut with "…"), every ``$`` escaped so matplotlib draws
    it rather than starting mathtext.

    >>> title_text("swap of $a_1_2$ arms")
    'swap of \\$a_1_2\\$ arms'
    >>> len(title_text("x" * 10_000)), title_text("x" * 10_000)[-1]
    (80, '…')
    """
    plain = _CONTROL.sub(" ", name).strip()
    if len(plain) > limit:
        plain = plain[: limit - 1].rstrip() + "…"
    return plain.replace("$", r"\$")
