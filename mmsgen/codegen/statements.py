"""The statements of an emitted C function, typed: what the emitter builds from a CSE'd program
and the templates print line by line (``templates/kernels/function.c.j2``).

- :class:`Let`: ``const <prefix>_real name = expr;``, one definition of the program;
- :class:`Store`: ``slot = expr;``, a definition kept in the intermediates' array of a function
  compiled part by part (:func:`mmsgen.codegen.emit.in_workspace`);
- :class:`Check`: a condition that must be positive, else the function returns ``status``;
- :class:`Comment`: the equation the lines below compute (the derivation's tags).
"""
from __future__ import annotations

from dataclasses import dataclass

CHART_STATUSES = ("MMS_ERR_SINGULAR", "MMS_ERR_MASS")   # what a chart's pivot test reports


@dataclass(frozen=True)
class Let:
    name: str
    expr: str
    kind = "let"


@dataclass(frozen=True)
class Store:
    slot: str
    expr: str
    kind = "store"


@dataclass(frozen=True)
class Check:
    condition: str          # a C expression that must be > 0
    status: str             # the status name returned otherwise (MMS_ERR_...)
    kind = "check"

    @property
    def code(self) -> str:
        """The status as the header's enumerator names it after the prefix: ERR_SINGULAR."""
        return self.status[len("MMS_"):]

    @property
    def tests_the_chart(self) -> bool:
        """Whether it is a pivot of the chart nu (a function with a fallback leaves the chart there)."""
        return self.status in CHART_STATUSES


@dataclass(frozen=True)
class Comment:
    text: str
    kind = "comment"
