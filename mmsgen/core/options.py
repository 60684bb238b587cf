"""How a model is generated: one configuration object that the derivation, the emitter and the
cache's key all read, instead of keyword arguments passed from hand to hand."""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from mmsgen.core.errors import UsageError
from mmsgen.core.text import is_c_identifier

REALS = ("double", "float")
REDUCTIONS = ("auto", "tree", "dense")


@dataclass(frozen=True)
class Options:
    """The choices of one generation (``mmsgen generate``'s options).

    prefix
        Names the files and prefixes every C symbol (None: the model's name).
    real
        The C's real type, ``double`` or ``float``.
    use_cse
        Common-subexpression elimination of every function.
    spin_free
        Wheel frames that do not spin with the wheel (§6.2).
    fold_parameters
        The default parameter values baked into the C.
    jacobians
        Also emit ``<prefix>_jacobian``, the exact d xdot / d (x, u).
    reduction
        How §5 is carried out: ``tree`` (recursions over the tree), ``dense`` (an LU of C_D and
        the assembled inertia matrix) or ``auto``.
    """
    prefix: str | None = None
    real: str = "double"
    use_cse: bool = True
    spin_free: bool = True
    fold_parameters: bool = False
    jacobians: bool = False
    reduction: str = "auto"

    def __post_init__(self):
        if self.prefix is not None and not is_c_identifier(self.prefix):   # it names files and every C symbol
            raise UsageError(f"prefix {self.prefix[:80]!r} is not a C identifier (letters, digits and _, "
                             "not a digit first)")
        if self.real not in REALS:
            raise UsageError(f"real must be double or float, not {self.real!r}")
        if self.reduction not in REDUCTIONS:
            raise UsageError(f"reduction must be auto, tree or dense, not {self.reduction!r}")

    def named(self, model_name: str) -> Options:
        """These options with the prefix set (the model's name unless one was given)."""
        return self if self.prefix else dataclasses.replace(self, prefix=model_name)

    def replace(self, **changes) -> Options:
        return dataclasses.replace(self, **changes)

    def key(self) -> list:
        """What the cache's key holds of them, in a fixed order."""
        return [self.prefix, self.use_cse, self.spin_free, self.real, self.fold_parameters, self.jacobians,
                self.reduction]
