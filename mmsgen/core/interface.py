"""The C interface of a generated model, named once: the status codes its functions return, the
functions that also have a batch entry point, and :class:`Interface`, the typed description of one
generated model (sizes, index names, signatures, outputs) that the generator writes beside the C
as ``meta.json`` and the runtime reads back. The emitted header's macros (``<PREFIX>_NX``,
``<PREFIX>_X_<NAME>``, ...) and the runtime's arrays are sized from the same description, so the
two cannot disagree.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

from mmsgen.core.text import c_macro_name

# the status codes every emitted function returns (the header's enum <prefix>_status)
STATUS = {"MMS_OK": 0, "MMS_ERR_SINGULAR": 1, "MMS_ERR_MASS": 2, "MMS_ERR_CONTACT": 3,
          "MMS_ERR_NONFINITE": 4, "MMS_ERR_NEWTON": 5, "MMS_ERR_STATE": 6, "MMS_ERR_ARGUMENT": 7,
          "MMS_ERR_PARAMETER": 8, "MMS_ERR_STEPSIZE": 9, "MMS_UNDERACTUATED": 10}
OK, SINGULAR, NEWTON = STATUS["MMS_OK"], STATUS["MMS_ERR_SINGULAR"], STATUS["MMS_ERR_NEWTON"]
UNDERACTUATED = STATUS["MMS_UNDERACTUATED"]
STATUS_DOC = {
    "MMS_OK": "success",
    "MMS_ERR_SINGULAR": "the mechanics is singular: the kept constraint rows lose rank, or the inertia vanishes on "
                        "their kernel (a relative test on the scaled system (9)-(10)); from <prefix>_complete and "
                        "<prefix>_jacobian also: the independent velocities do not determine the dependent ones "
                        "at this configuration (the block C_D is near singular there)",
    "MMS_ERR_MASS": "the inertia matrix M of (9) is not positive definite (a body without mass or inertia)",
    "MMS_ERR_CONTACT": "a contact point is undefined (a wheel lies flat on the ground)",
    "MMS_ERR_NONFINITE": "an output is not finite (NaN or infinity in the inputs or parameters; the outputs are "
                         "tested through their sum, so outputs near the overflow threshold count too)",
    "MMS_ERR_NEWTON": "the projection on the holonomic contact constraints did not converge",
    "MMS_ERR_STATE": "the orientation quaternion is far from unit norm (|q|^2 outside (0.25, 4))",
    "MMS_ERR_ARGUMENT": "an argument outside its documented range (a stepper other than 0 or 1, a negative step "
                        "count, a step or time that is not finite); nothing was computed",
    "MMS_ERR_PARAMETER": "the parameters are not physical (a mass, radius or principal inertia that is not "
                         "positive, an inertia that breaks the triangle inequality in a model with strict_inertia, "
                         "negative gravity, spring or damping, a value beyond 1e6 in magnitude): the loader's checks, made by prepare for every "
                         "parameter set",
    "MMS_ERR_STEPSIZE": "the error-controlled integrator needed a step below TOL_STEP to meet the tolerances asked "
                        "(the motion is too fast or singular there for that accuracy)",
    "MMS_UNDERACTUATED": "from <prefix>_inverse_dynamics: the joint torques cannot produce the accelerations asked "
                         "(an under-actuated vehicle); the least-squares torques and the acceleration they leave "
                         "are written all the same",
}

BATCHED = ("rhs", "residuals", "outputs")   # functions also emitted as <prefix>_<name>_batch over n rows

# the header's index macros, <PREFIX>_<GROUP>_<NAME>: the group of each array a function reads or writes
MACRO_GROUPS = {"x": "X", "xdot": "X", "u": "U", "p": "P", "pw": "PW", "lambda": "LAMBDA", "velocity": "CV",
                "holonomic": "HOL", "y": "Y", "energy": "ENERGY", "init": "INIT"}
DERIVED_GROUP = "PW_D"        # a derived quantity's workspace entry (pw's d_<name>)


def prefix_macro(prefix: str) -> str:
    """The prefix of every macro of a model's header: its C prefix in upper case."""
    return c_macro_name(prefix)


def index_macro(PREFIX: str, array: str, name: str) -> str:
    """The header's macro of the entry ``name`` of ``array``: <PREFIX>_X_V0Y for the state's V0y."""
    return f"{PREFIX}_{MACRO_GROUPS[array]}_{c_macro_name(name)}"


def macro_key(name: str) -> str:
    """What two names must not share within one group (the loader refuses the second)."""
    return c_macro_name(name)


@dataclass(frozen=True)
class Sizes:
    """The header's size macros (``<PREFIX>_NX`` ...), in lower case."""
    nx: int          # the state (layout.py)
    nin: int         # inputs: one torque per joint
    np: int          # parameters
    npw: int         # the workspace <prefix>_prepare fills from them
    nlambda: int     # Lagrange multipliers, one per constraint row of (10)
    nhol: int        # holonomic residuals: contact heights, couplings, loop closures
    nfree: int       # the projection's free coordinates
    ny: int          # named outputs
    nq: int          # configuration entries (quaternion, position, joint coordinates)
    nv: int          # independent velocities nu
    nd: int          # dependent velocities v_D

    KEYS = ("NX", "NIN", "NP", "NPW", "NLAMBDA", "NHOL", "NFREE", "NY", "NQ", "NV", "ND")

    @classmethod
    def from_macros(cls, sizes: dict) -> Sizes:
        return cls(*(int(sizes[k]) for k in cls.KEYS))

    def macros(self) -> dict:
        """NAME -> value, as the header names them."""
        return dict(zip(self.KEYS, dataclasses.astuple(self)))


@dataclass(frozen=True)
class Signature:
    """One emitted function: its inputs (``pw``: the workspace) and its outputs with their lengths."""
    name: str
    args: tuple
    outputs: tuple          # (name, length) pairs

    def output_size(self, name: str) -> int:
        return dict(self.outputs)[name]


@dataclass(frozen=True)
class Interface:
    """One generated model as its C presents itself: what ``meta.json`` holds, typed. Lists of
    names are in the C's index order."""
    prefix: str
    model: str
    source_hash: str
    version: str
    real: str                      # the C's real type: double or float
    fold_parameters: bool
    sizes: Sizes
    states: tuple
    state_units: tuple
    inputs: tuple
    params: tuple                  # (name, default, unit) of each parameter
    lambdas: tuple
    lambda_doc: tuple
    lambda_units: tuple            # N for a force, N m for a moment, '' for a coupling's multiplier
    holonomic: tuple
    velocity_rows: tuple
    outputs: tuple
    output_units: tuple
    output_doc: tuple              # each named output's description (the model file's own, or what it is)
    independent: tuple             # the independent velocities nu
    dependent: tuple               # the dependent velocities v_D
    velocity_names: tuple          # the model's velocities in the model's order (eta0, rdot)
    coordinates: tuple             # the joint coordinates
    free_coordinates: tuple
    spin_free: bool
    speed: str | None
    speed_scale: str
    derived: tuple                 # (name, expression text) of the model's derived quantities
    has_inputs: bool               # <prefix>_inputs and <prefix>_simulate (a scenario's laws)
    redundant_rows: tuple
    reduction: str                 # dense or tree
    batched: tuple
    functions: tuple               # Signature of every function, prepare first
    ops: dict                      # operations after CSE, per function
    ops_before_cse: dict
    section_ops: dict
    timings: dict
    ground_up: tuple
    ground_forward: tuple
    reference_left: tuple
    reference_forward: tuple
    initial: tuple                 # (name, default) of the entries of <prefix>_initial_state
    extra: dict = field(default_factory=dict, compare=False)   # keys a later generator added

    @classmethod
    def from_json(cls, meta: dict) -> Interface:
        """The typed view of a ``meta.json``."""
        names = {f.name for f in dataclasses.fields(cls)} - {"extra"}
        values = {}
        for f in dataclasses.fields(cls):
            if f.name == "extra":
                continue
            v = meta.get(f.name, DEFAULTS.get(f.name))
            if f.name == "sizes":
                v = Sizes.from_macros(v)
            elif f.name == "functions":
                v = tuple(Signature(d["name"], tuple(d["args"]), tuple((a, int(n)) for a, n in d["outputs"]))
                          for d in v)
            elif f.name in ("params", "derived", "initial"):
                v = tuple(tuple(e) for e in v)
            elif isinstance(v, list):
                v = tuple(v)
            values[f.name] = v
        return cls(**values, extra={k: v for k, v in meta.items() if k not in names})

    def function(self, name: str) -> Signature:
        """The signature of ``<prefix>_<name>``; a KeyError when the model has no such function."""
        for f in self.functions:
            if f.name == name:
                return f
        raise KeyError(name)

    def has_function(self, name: str) -> bool:
        return any(f.name == name for f in self.functions)

    @property
    def param_names(self) -> list:
        return [p[0] for p in self.params]

    @property
    def has_chart_fallback(self) -> bool:
        """Whether the emitted rhs solves the constrained system (9)-(10) where its chart fails
        (every model but those the tree alone reduces, above 64 velocities)."""
        return self.has_function("motion_terms")


DEFAULTS = {"real": "double", "fold_parameters": False, "state_units": (), "output_units": (), "lambda_doc": (), "lambda_units": (), "output_doc": (),
            "speed_scale": "1", "derived": (), "has_inputs": False, "redundant_rows": (), "batched": (),
            "section_ops": {}, "timings": {}, "ops_before_cse": {}, "reference_left": (0.0, 1.0, 0.0),
            "reference_forward": (1.0, 0.0, 0.0), "speed": None}
