"""Linguistic hedges on rule clauses, and the parser of a clause's text.

A clause reads ``"[hedge ...] TERM"``: the words before the term name are hedges applied right to
left, so ``"not very good"`` is 1 − μ_good², and ``"very not good"`` is (1 − μ_good)². Term names
may contain spaces (MATLAB files have them), so a clause is parsed against the variable's term
names: the whole text is a term if it names one, otherwise leading hedge words are taken off one
at a time until the rest names a term.

======================== ======================= ===============================
hedge                    membership              reference
======================== ======================= ===============================
``not``                  1 − μ                   Zadeh's complement
``very``                 μ²                      Zadeh's concentration
``extremely``            μ³
``somewhat``             √μ                      Zadeh's dilation
``more_or_less``         √μ                      (alias of ``somewhat``)
======================== ======================= ===============================
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Iterable

import numpy as np

#: hedge name → function of the membership degree (element-wise).
HEDGES: dict[str, Callable[[Any], Any]] = {
    "not": lambda m: 1.0 - m,
    "very": lambda m: m * m,
    "extremely": lambda m: m * m * m,
    "somewhat": np.sqrt,
    "more_or_less": np.sqrt,
}


@dataclass(frozen=True)
class Clause:
    """A parsed clause: the hedges (outermost first) and the term they modify."""

    hedges: tuple[str, ...]
    term: str

    @property
    def negated_only(self) -> bool:
        """True when the clause is ``TERM`` or ``not TERM`` (what MATLAB and scikit-fuzzy hold)."""
        return self.hedges in ((), ("not",))

    def text(self) -> str:
        """The clause written back in its normal form (single spaces).

        Examples
        --------
        >>> Clause(("not", "very"), "good").text()
        'not very good'
        """
        return " ".join((*self.hedges, self.term))


def parse_clause(text: str, terms: Iterable[str]) -> Clause:
    """The :class:`Clause` that ``text`` writes: the shortest run of leading hedge words whose
    rest names one of ``terms``; when none does, every leading hedge word is taken off and the
    rest is returned as the (unknown) term, for the caller to report.

    Examples
    --------
    >>> parse_clause("not  very good", ["poor", "good"])
    Clause(hedges=('not', 'very'), term='good')
    >>> parse_clause("very good", ["very good", "good"])   # a term's own name wins
    Clause(hedges=(), term='very good')
    >>> parse_clause("very goood", ["good"]).term
    'goood'
    """
    names = set(terms)
    words = text.split()
    hedges: list[str] = []
    while True:
        rest = " ".join(words)
        if rest in names or not words or words[0] not in HEDGES or len(words) == 1:
            return Clause(tuple(hedges), rest)
        hedges.append(words.pop(0))


def apply(hedges: tuple[str, ...], mu: Any) -> Any:
    """``mu`` with ``hedges`` applied, innermost (last) first.

    Examples
    --------
    >>> float(apply(("not", "very"), np.float64(0.5)))
    0.75
    """
    for name in reversed(hedges):
        mu = HEDGES[name](mu)
    return mu
