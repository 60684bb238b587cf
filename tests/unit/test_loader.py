"""The loader (model.loader) on small files: a model loads into its typed form, and a bad field is
one located error naming the file, the line and the field."""
from __future__ import annotations

import pytest

from mmsgen.core.errors import ModelError

from .models import DISC, PENDULUM, load


def test_a_small_model_loads(tmp_path):
    model = load(tmp_path, PENDULUM, "pendulum")
    assert [b.name for b in model.bodies] == ["base", "link"] and model.coordinates == ("r",)
    assert model.n_velocities == 7 and model.bodies[1].joint.type == "revolute"
    assert [p.name for p in model.parameters] == ["M0", "m", "l", "Ic", "g"]


def test_a_bad_field_is_located(tmp_path):
    text = DISC.replace("    mass: m\n", "    mass: -1\n")
    with pytest.raises(ModelError) as err:
        load(tmp_path, text, "disc")
    line = text.splitlines().index("    mass: -1") + 1
    assert err.value.file.endswith("disc.yaml") and err.value.line == line and err.value.field == "bodies[0].mass"


def test_two_names_of_one_macro_are_refused(tmp_path):
    """The header's macros are upper case: M and m would both be <PREFIX>_P_M (core.interface)."""
    text = DISC.replace("  g: {value: 9.81}\n", "  g: {value: 9.81}\n  M: {value: 1.0}\n")
    with pytest.raises(ModelError, match="only in case"):
        load(tmp_path, text, "disc")
