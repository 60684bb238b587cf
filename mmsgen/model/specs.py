"""Values given on the command line: numbers, NAME=VALUE assignments, START:STOP:STEP ranges and
sampling distributions. Every malformed spec raises ``UsageError`` with a one-line message naming
the option and what was expected (the CLI turns it into exit status 2)."""
from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import TYPE_CHECKING

if TYPE_CHECKING:                    # numpy only where a sample is drawn: the CLI starts without it
    import numpy as np

from mmsgen.core.errors import UsageError

MAX_POINTS = 100000


def number(text: str, what: str) -> float:
    """A finite number of at most MAX_VALUE in magnitude (the loader's bound on every value, validity.MAX_VALUE: a
    parameter, an initial value, a speed, a sweep's axis), written as a safe expression (``0.3``,
    ``pi/10``, ``2*0.04``)."""
    from mmsgen.model.expr import ExprError, float_value, parse_expr   # SymPy: only where a value is read
    from mmsgen.model.validity import MAX_VALUE
    try:
        expr = parse_expr(text, {})
    except ExprError as exc:
        kind = "is not finite" if "finite" in str(exc) or "too large" in str(exc) else "is not a number"
        raise UsageError(f"{what}: '{text}' {kind} ({exc})") from None
    if expr.free_symbols:
        raise UsageError(f"{what}: '{text}' is not a number (it names {', '.join(sorted(map(str, expr.free_symbols)))})")
    try:
        value = float_value(expr, {})
    except ExprError as exc:
        raise UsageError(f"{what}: '{text}' {exc}") from None    # "not finite", "divides by zero", ...
    if not abs(value) <= MAX_VALUE:
        raise UsageError(f"{what}: {text[:40]} is {value:.3g}, beyond the range accepted (|value| <= {MAX_VALUE:g} in "
                         "SI units, as in model files)")
    return value


def split_assignment(item: str, what: str) -> tuple[str, str]:
    if "=" not in item:
        raise UsageError(f"{what} '{item}' must be NAME=VALUE")
    name, value = (s.strip() for s in item.split("=", 1))
    if not name:
        raise UsageError(f"{what} '{item}' has no name before '='")
    return name, value


def assignments(items, what: str) -> dict:
    """NAME=VALUE items as a dict of numbers; a repeated name is an error."""
    out = {}
    for item in items:
        name, value = split_assignment(item, what)
        if name in out:
            raise UsageError(f"{what} {name} is given twice")
        out[name] = number(value, f"{what} {name}")
    return out


def speeds(text: str, what: str = "--speed") -> list:
    """START:STOP:STEP (a range, as value_range) or VALUE (one speed)."""
    if ":" in text:
        return value_range(text, what)
    return [number(text, what)]


def value_range(text: str, what: str) -> list:
    """START:STOP:STEP, both ends included (STOP when it lies on the grid up to 1e-9 of a step)."""
    parts = text.split(":")
    if len(parts) != 3:
        raise UsageError(f"{what} '{text}' must be START:STOP:STEP")
    a, b, s = (number(x, what) for x in parts)
    if not s > 0 or b < a or (b - a) / s > MAX_POINTS:     # (b - a) / s: at most 2e6 / a positive step
        raise UsageError(f"{what} '{text}': need STEP > 0, STOP >= START and at most {MAX_POINTS} points")
    n = int(math.floor((b - a) / s + 1e-9)) + 1
    return [a + k * s for k in range(n)]


def grid_axis(item: str) -> tuple[str, list]:
    """--grid NAME=START:STOP:STEP."""
    name, spec = split_assignment(item, "--grid")
    return name, value_range(spec, f"--grid {name}")


@dataclass(frozen=True)
class Distribution:
    """normal(mu, sigma) or uniform(a, b), sampled with a numpy Generator."""
    kind: str
    a: float
    b: float

    def sample(self, rng: np.random.Generator, k: int) -> np.ndarray:
        if self.kind == "normal":
            return rng.normal(self.a, self.b, k)
        return rng.uniform(self.a, self.b, k)

    def __str__(self):
        return f"{self.kind}({self.a!r}, {self.b!r})"


_DIST = re.compile(r"^\s*(normal|uniform)\s*\((.*)\)\s*$")


def distribution(item: str) -> tuple[str, Distribution]:
    """--initial-dist NAME=normal(mu,sigma) or NAME=uniform(a,b)."""
    name, spec = split_assignment(item, "--initial-dist")
    m = _DIST.match(spec)
    what = f"--initial-dist {name}"
    if not m:
        raise UsageError(f"{what}: '{spec}' must be normal(mu,sigma) or uniform(a,b)")
    args = [x for x in m.group(2).split(",")]
    if len(args) != 2:
        raise UsageError(f"{what}: {m.group(1)} takes two numbers, got '{m.group(2)}'")
    a, b = (number(x.strip(), what) for x in args)
    if m.group(1) == "normal" and not b > 0:
        raise UsageError(f"{what}: normal(mu, sigma) needs sigma > 0")
    if m.group(1) == "uniform" and not b > a:
        raise UsageError(f"{what}: uniform(a, b) needs b > a")
    return name, Distribution(m.group(1), a, b)
