"""Run-time tolerances of the generated code, by precision.

They enter the symbolic checks as symbols and print as header macros (``<PREFIX>_TOL_*``), so the
float build gets tolerances a float can meet.
"""
import sympy as sp

TOL_CONTACT = sp.Symbol("TOL_CONTACT", positive=True)   # |d|^2 of a rim: below it the wheel lies flat
TOL_PIVOT2 = sp.Symbol("TOL_PIVOT2", positive=True)     # pivot^2 of the constraint block: singular below
TOL_PARAMETER = sp.Symbol("TOL_PARAMETER", positive=True)  # what rounding may leave of a parameter equality

VALUES = {
    "double": {"TOL_CONTACT": 1e-12, "TOL_PIVOT2": 1e-18, "TOL_NEWTON": 1e-14, "TOL_ACCEPT": 1e-9,
               "TOL_QUAT": 1e-12, "TOL_SOLVE": 1e-300, "TOL_PARAMETER": 1e-12, "TOL_STEP": 1e-14},
    "float": {"TOL_CONTACT": 1e-6, "TOL_PIVOT2": 1e-10, "TOL_NEWTON": 2e-7, "TOL_ACCEPT": 1e-4,
              "TOL_QUAT": 1e-6, "TOL_SOLVE": 1e-30, "TOL_PARAMETER": 1e-5, "TOL_STEP": 1e-6},
}
DOC = {
    "TOL_CONTACT": "squared in-plane length of the vertical in a wheel frame below which the wheel lies flat",
    "TOL_PIVOT2": "squared pivot of the dependent constraint block below which it is reported singular",
    "TOL_NEWTON": "contact height (m) at which the projection stops iterating",
    "TOL_ACCEPT": "contact height (m) the projection must reach",
    "TOL_QUAT": "squared quaternion norm below which a state is rejected",
    "TOL_SOLVE": "pivot magnitude below which the small projection system is singular",
    "TOL_STEP": "step of the error-controlled integrator, relative to max(1, |t|), below which it gives up",
    "TOL_PARAMETER": "relative amount by which prepare lets a parameter equality fail (a flat body's I1 + I2 = I3)",
}
