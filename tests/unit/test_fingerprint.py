"""The cache's fingerprint covers what changes generated code, and only that."""
from __future__ import annotations

from mmsgen.codegen.generate import fingerprinted_files, generator_fingerprint


def test_the_fingerprint_covers_the_derivation_the_code_generation_and_the_templates():
    labels = {label for label, _ in fingerprinted_files()}
    assert {"derivation/dynamics.py", "derivation/newton_euler.py", "codegen/emit.py", "codegen/printer.py",
            "templates/model.c.j2", "model/loader.py", "core/layout.py"} <= labels


def test_editing_the_cli_the_runtime_or_an_export_keeps_the_cache():
    labels = {label for label, _ in fingerprinted_files()}
    assert not [x for x in labels if x.split("/")[0] in ("runtime", "analysis", "export") or x in ("cli.py", "api.py")]
    assert len(generator_fingerprint()) == 16
