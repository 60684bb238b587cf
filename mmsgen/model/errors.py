"""The one error a bad model or scenario file gives: located at file:line:column and a field path,
printed by the CLI as one line with exit status 2."""
from __future__ import annotations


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


def field_name(path) -> str:
    """A field path as the user reads it: bodies[2].joint.axis."""
    out = ""
    for part in path:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out
