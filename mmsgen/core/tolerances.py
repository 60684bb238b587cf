"""Run-time tolerances of the generated code, by precision.

They enter the symbolic checks as symbols and print as header macros (``<PREFIX>_TOL_*``), so the
float build gets tolerances a float can meet.
"""
import sympy as sp

TOL_CONTACT = sp.Symbol("TOL_CONTACT", positive=True)   # |d|^2 of a rim: below it the wheel lies flat
TOL_CHART2 = sp.Symbol("TOL_CHART2", positive=True)     # (pivot / its row's norm)^2 of C_D: the chart is left below
TOL_PARAMETER = sp.Symbol("TOL_PARAMETER", positive=True)  # what rounding may leave of a parameter equality

VALUES = {
    "double": {"TOL_CONTACT": 1e-12, "TOL_CHART2": 1e-6, "TOL_RANK": 1e-11, "TOL_NEWTON": 1e-14, "TOL_ACCEPT": 1e-9,
               "TOL_QUAT": 1e-12, "TOL_SOLVE": 1e-300, "TOL_PARAMETER": 1e-12, "TOL_STEP": 1e-14,
               "TOL_ACTUATION": 1e-9, "TOL_LOAD": 1e-9},
    "float": {"TOL_CONTACT": 1e-6, "TOL_CHART2": 1e-4, "TOL_RANK": 1e-5, "TOL_NEWTON": 2e-7, "TOL_ACCEPT": 1e-4,
              "TOL_QUAT": 1e-6, "TOL_SOLVE": 1e-30, "TOL_PARAMETER": 1e-5, "TOL_STEP": 1e-6,
              "TOL_ACTUATION": 1e-4, "TOL_LOAD": 1e-4},
}
DOC = {
    "TOL_CONTACT": "squared in-plane length of the vertical in a wheel frame below which the wheel lies flat",
    "TOL_CHART2": "squared ratio of a pivot of the block C_D to the norm of its row below which the dynamics "
                  "are solved without it, by the constrained system (9)-(10) itself",
    "TOL_RANK": "pivot of the scaled constrained system (9)-(10) below which the mechanics is singular (the "
                "contacts lose rank or the inertia vanishes on their kernel)",
    "TOL_NEWTON": "contact height (m) at which the projection stops iterating",
    "TOL_ACCEPT": "contact height (m) the projection must reach",
    "TOL_QUAT": "squared quaternion norm below which a state is rejected",
    "TOL_SOLVE": "pivot magnitude below which the small projection system is singular",
    "TOL_STEP": "step of the error-controlled integrator, relative to max(1, |t|), below which it gives up",
    "TOL_ACTUATION": "relative residual of B u = M nud - f above which inverse_dynamics reports the accelerations "
                     "asked out of the torques' reach",
    "TOL_LOAD": "normal force, relative to max(1 N, the largest |normal force|), below which contacts_valid "
                "says a contact would lift off (what rounding leaves of a contact without load)",
    "TOL_PARAMETER": "relative amount by which prepare lets a parameter equality fail (a flat body's I1 + I2 = I3)",
}
