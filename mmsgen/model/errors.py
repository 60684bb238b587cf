"""Where a model file's errors point: a field path as the user reads it (the error itself,
:class:`~mmsgen.core.errors.ModelError`, is with the others in :mod:`mmsgen.core.errors`)."""
from __future__ import annotations


def field_name(path) -> str:
    """A field path as the user reads it: bodies[2].joint.axis."""
    out = ""
    for part in path:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out
