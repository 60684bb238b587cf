"""The errors a user of mmsgen sees, in one place. Each is reported by the CLI as one line:

- :class:`ModelError`: a bad model or scenario file, located at file:line:column and a field path
  (exit status 2);
- :class:`UsageError`: a bad request (an unknown name, a value out of range; exit status 2);
- :class:`FileProblem`: a path mmsgen cannot or must not use (exit status 2);
- :class:`StatusError` and :class:`RunFailed`: a status other than OK from the generated C, said
  in the user's terms (:func:`status_text`; exit status 3);
- :class:`ModelWarning`: a model file accepted with a doubt (a located warning);
- :class:`ValidityWarning`: a run that went on where the persistent-contact model is no longer
  physics (a warning, never silence).
"""
from __future__ import annotations

from mmsgen.core.interface import SINGULAR, STATUS, STATUS_DOC


class ModelError(Exception):
    """A problem in a model file, located at file:line:column and a field path."""

    def __init__(self, file: str, line: int | None, column: int | None, field: str, message: str):
        self.file, self.line, self.column, self.field, self.message = file, line, column, field, message
        super().__init__(str(self))

    def __str__(self):
        where = self.file
        if self.line is not None:
            where += f":{self.line}"
            if self.column is not None:
                where += f":{self.column}"
        return f"{where}: {self.field}: {self.message}" if self.field else f"{where}: {self.message}"


class UsageError(Exception):
    """A bad request from the user (unknown name, bad value): reported as one line, exit 2."""


class ViewError(Exception):
    """A run that cannot be viewed (``mmsgen view``): a message in the user's terms, exit 2."""


class FileProblem(Exception):
    """A path mmsgen cannot or must not use: reported as one line naming it, exit status 2."""

    def __init__(self, path, reason: str):
        self.path, self.reason = str(path), reason
        super().__init__(f"{path}: {reason}")


def status_text(status: int, interface=None) -> str:
    """What a status means; with a model's :class:`~mmsgen.core.interface.Interface` (or its
    ``meta`` dictionary), what it means for that model (a model reduced by the tree alone has no
    fallback where a pivot of its elimination vanishes)."""
    if interface is not None and status == SINGULAR:
        independent, fallback = _chart(interface)
        if not fallback:
            return ("a pivot of the tree reduction's elimination vanished: the independent velocities "
                    + ", ".join(independent) + " do not determine the others here, though the mechanics may "
                    "be regular (above 64 velocities the reduction by the tree has no fallback to the constrained "
                    "system (9)-(10)); choose other independent velocities (independent_velocities in the model "
                    "file), or generate with --reduction dense, which has one")
    texts = {code: STATUS_DOC[name] for name, code in STATUS.items()}
    return texts.get(status, f"unknown status {status}")


def _chart(interface) -> tuple:
    if isinstance(interface, dict):          # a generation's meta dictionary, as the API hands it out
        return interface["independent"], any(f["name"] == "motion_terms" for f in interface["functions"])
    return interface.independent, interface.has_chart_fallback


class StatusError(RuntimeError):
    """A status other than OK from the emitted code (the CLI exits 3)."""

    def __init__(self, function, status, message=None):
        self.status = status
        super().__init__(message or f"{function} returned status {status}: {status_text(status)}")


class RunFailed(StatusError):
    """A simulation that stopped at a step the emitted code refused: ``t`` and ``xs`` hold the
    steps that succeeded (the initial state first), ``status`` why the next one failed."""

    def __init__(self, function, status, t, xs, message=None):
        super().__init__(function, status, message)
        self.t, self.xs = t, xs


class ModelWarning(UserWarning):
    """Something in a model file that is accepted but probably wrong (an inertia that breaks the
    triangle inequality), located as a :class:`ModelError` is; the CLI says it on one line."""

    def __init__(self, error: ModelError):
        self.error = error
        super().__init__(str(error))


class ValidityWarning(UserWarning):
    """A run went on where the persistent-contact model is no longer physics (a contact would lift
    off, or slip given its friction coefficient): its samples there have valid = 0, and
    ``CompiledModel.last_events`` holds the located events."""
