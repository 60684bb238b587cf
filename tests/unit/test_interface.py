"""The C interface (core.interface): a generation's meta.json read back typed, and the header's
macro names made in one place."""
from __future__ import annotations

from mmsgen.core.interface import STATUS, Interface, Sizes, index_macro, prefix_macro


def meta() -> dict:
    return {"prefix": "disc", "model": "disc", "source_hash": "0" * 64, "version": "0.1.0", "real": "double",
            "fold_parameters": False, "sizes": {"NX": 13, "NIN": 0, "NP": 3, "NPW": 11, "NLAMBDA": 3, "NHOL": 1,
                                                 "NFREE": 1, "NY": 16, "NQ": 7, "NV": 3, "ND": 3},
            "states": ["quat_w"], "state_units": [""], "inputs": [], "params": [["r", 0.1, "m"]], "lambdas": [],
            "lambda_doc": [], "holonomic": ["height_rim"], "velocity_rows": [], "outputs": ["roll"],
            "output_units": ["rad"], "independent": ["Omega0x"], "dependent": ["V0x"], "velocity_names": [],
            "coordinates": [], "free_coordinates": ["height"], "spin_free": True, "speed": None,
            "speed_scale": "1", "derived": [], "has_inputs": False, "redundant_rows": [], "reduction": "dense",
            "batched": ["rhs"], "functions": [{"name": "prepare", "args": ["p"], "outputs": [["pw", 11]]},
                                              {"name": "motion_terms", "args": ["x", "u", "pw"], "outputs": []}],
            "ops": {"rhs": 1}, "ops_before_cse": {}, "section_ops": {}, "timings": {}, "ground_up": [0, 0, 1],
            "ground_forward": [1, 0, 0], "reference_left": [0, 1, 0], "reference_forward": [1, 0, 0],
            "initial": [["x", 0.0]], "added_later": 1}


def test_meta_read_back_typed():
    iface = Interface.from_json(meta())
    assert iface.sizes == Sizes(13, 0, 3, 11, 3, 1, 1, 16, 7, 3, 3) and iface.sizes.macros()["NPW"] == 11
    assert iface.param_names == ["r"] and iface.function("prepare").output_size("pw") == 11
    assert iface.has_chart_fallback and iface.extra == {"added_later": 1}


def test_macros_and_statuses():
    assert prefix_macro("disc") == "DISC" and index_macro("DISC", "x", "V0y") == "DISC_X_V0Y"
    assert index_macro("DISC", "lambda", "rim_x") == "DISC_LAMBDA_RIM_X"
    assert STATUS["MMS_OK"] == 0 and len(set(STATUS.values())) == len(STATUS)
