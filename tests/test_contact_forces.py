"""<prefix>_contact_forces and <prefix>_contacts_valid, the C functions for the ground forces and the
persistent-contact model's validity (issue 36, item 14): checked against statics worked by hand from
Meijaard et al.'s published parameters, against the Python run pipeline's own computation from the
multipliers (numpy, mmsgen.runtime.events), and on a redundant set of contacts."""
from __future__ import annotations

import numpy as np
import pytest

from mmsgen.runtime import events

from .conftest import compiled


def published_static_loads(meijaard) -> tuple[float, float]:
    """(front, rear) normal forces of the benchmark at rest, upright: the weight shared by the
    moments about the rear contact, from the published masses and mass-centre positions."""
    q = {k: v["value"] for k, v in meijaard["parameters"].items()}
    m = q["mR"] + q["mB"] + q["mH"] + q["mF"]
    x_com = (q["mB"] * q["xB"] + q["mH"] * q["xH"] + q["mF"] * q["w"]) / m
    front = m * q["g"] * x_com / q["w"]
    return front, m * q["g"] - front


@pytest.mark.parametrize("speed", [0.0, 4.0])
def test_upright_loads_are_the_published_statics(bike, meijaard, speed):
    """Upright and straight, at rest or rolling steadily, the wheels carry the weight as statics
    shares it (309.30 N front, 612.84 N rear), with no tangential force."""
    p = bike.parameters()
    x = bike.initial_state({"V0y": speed})
    normal, tangential = bike.contact_forces(x, np.zeros(bike.nin), p)
    front, rear = published_static_loads(meijaard)
    names = [c.name for c in bike.model.contacts]
    assert normal[names.index("front")] == pytest.approx(front, rel=1e-12)
    assert normal[names.index("rear")] == pytest.approx(rear, rel=1e-12)
    assert np.all(np.abs(tangential) < 1e-9)
    assert list(bike.contacts_valid(x, np.zeros(bike.nin), p)) == [1, 1]


def _random_states(cm, rng, n):
    """Consistent states of the benchmark leaning, steering and turning, some of them far enough
    from upright running that a wheel would lift off."""
    from mmsgen.core.errors import StatusError
    out = []
    for _ in range(4 * n):
        values = {"roll": rng.uniform(-1.2, 1.2), "r1": rng.uniform(-1.0, 1.0), "V0y": rng.uniform(-8, 8),
                  "Omega0y": rng.uniform(-3, 3), "r1dot": rng.uniform(-8, 8)}
        try:
            out.append(cm.initial_state(values))
        except StatusError:        # an attitude the contacts cannot reach, a singular chart: draw again
            continue
        if len(out) == n:
            return out
    raise AssertionError(f"only {len(out)} of {n} random states were reachable")


def test_forces_and_verdicts_agree_with_the_multipliers(bike):
    """At 200 random states and torques: the C's forces are the Python pipeline's (numpy from the
    multipliers of <prefix>_dynamics) to 1e-12 of their scale, and the C's verdict is the
    pipeline's rule (N >= -tol, T <= mu N + tol) contact by contact, lift-off and slip both seen."""
    rng = np.random.default_rng(7)
    p = bike.parameters()
    names = [c.name for c in bike.model.contacts]
    seen = set()
    for x in _random_states(bike, rng, 200):
        u = rng.normal(0, 30, bike.nin)
        normal, tangential = bike.contact_forces(x, u, p)
        _, lam = bike.dynamics(x, u, p)
        N, T = events.contact_forces(bike, x, lam)
        scale = max(1.0, float(np.abs(lam).max()))
        assert np.abs(normal - N).max() < 1e-12 * scale and np.abs(tangential - T).max() < 1e-12 * scale
        mu = rng.uniform(0.05, 1.5, len(names))
        tol = events.LOAD_TOL * max(1.0, float(np.abs(N).max()))
        expected = [int(n >= -tol and t <= m * n + tol) for n, t, m in zip(N, T, mu)]
        assert list(bike.contacts_valid(x, u, p, mu)) == expected
        assert list(bike.contacts_valid(x, u, p)) == [int(n >= -tol) for n in N]
        assert list(bike.contacts_valid(x, u, p, {names[0]: mu[0]})) == \
            [expected[0], int(N[1] >= -tol)]              # a contact without mu: lift-off only
        seen |= {("liftoff" if n < -tol else "slip" if t > m * n + tol else "ok") for n, t, m in zip(N, T, mu)}
    assert seen == {"ok", "slip", "liftoff"}, seen


def test_a_redundant_set_is_not_judged():
    """The four-wheeled cart on rigid axles has a dropped row: its multipliers are one sharing of
    the load among many, so the C judges no contact (-1), as the FMU and the run pipeline say. Any
    sharing carries the weight: at rest on the level, the normal forces sum to (20 + 4 x 0.5 + 5) kg g."""
    cm = compiled("cart4")
    p = cm.parameters()
    x = cm.initial_state({})
    u = np.zeros(cm.nin)
    assert events.redundant_contacts(cm)
    assert list(cm.contacts_valid(x, u, p, [0.5] * 4)) == [-1] * 4
    normal, _ = cm.contact_forces(x, u, p)
    assert normal.sum() == pytest.approx(27.0 * 9.81, rel=1e-12)


@pytest.mark.parametrize("stem", ["snakeboard", "chaplygin_sleigh", "rolling_disc", "two_wheeled_robot", "bicycle_toroidal"])
def test_every_kind_of_contact_row_agrees_with_the_pipeline(stem):
    """Skates (normal and lateral rows), point supports, discs, tori: the C's forces are the pipeline's from the
    multipliers, at the initial state moved by random rates and torques."""
    cm = compiled(stem)
    p = cm.parameters()
    rng = np.random.default_rng(3)
    x0 = cm.initial_state({})
    for _ in range(20):
        x = x0.copy()
        x[cm.independent_slice] = rng.normal(0, 1, cm.interface.sizes.nv)
        x = cm.complete(x, p)
        u = rng.normal(0, 1, cm.nin)
        normal, tangential = cm.contact_forces(x, u, p)
        N, T = events.contact_forces(cm, x, cm.dynamics(x, u, p)[1])
        scale = max(1.0, float(np.abs(N).max()))
        assert np.abs(normal - N).max() < 1e-12 * scale and np.abs(tangential - T).max() < 1e-12 * scale


def test_the_forces_from_given_multipliers_are_the_same_and_refuse_what_they_cannot_vouch_for(bike):
    """<prefix>_contact_forces_from (what the FMU calls after its dynamics): the forces of
    <prefix>_contact_forces from the multipliers given; a quaternion far from unit norm is
    MMS_ERR_STATE and a multiplier that is not finite MMS_ERR_NONFINITE, the outputs untouched."""
    from mmsgen.core.interface import STATUS
    p = bike.parameters()
    u = np.array([3.0, -1.0, 0.5])[:bike.nin]
    x = bike.initial_state({"roll": 0.2, "r1": 0.3, "V0y": 4.0, "r1dot": 1.0})
    _, lam = bike.dynamics(x, u, p)
    n = len(bike.model.contacts)

    def from_(x, lam):
        normal, tangential = np.full(n, 7.0), np.full(n, 7.0)
        st = bike._call_raw("contact_forces_from", [x, lam], normal, tangential, check=False)
        return st, normal, tangential
    st, normal, tangential = from_(x, lam)
    N, T = bike.contact_forces(x, u, p)
    assert st == 0 and np.array_equal(normal, N) and np.array_equal(tangential, T)
    bad = x.copy()
    bad[:4] *= 3.0                       # |q|^2 = 9
    assert from_(bad, lam)[0] == STATUS["MMS_ERR_STATE"]
    lam_nan = lam.copy()
    lam_nan[0] = np.nan
    st, normal, _ = from_(x, lam_nan)
    assert st == STATUS["MMS_ERR_NONFINITE"] and np.all(normal == 7.0)


def test_a_friction_coefficient_that_is_nan_is_refused(bike):
    """A NaN coefficient compares false with every force: read as 'no limit' it would say 'no slip'
    without having judged it. It is MMS_ERR_ARGUMENT."""
    from mmsgen.core.errors import StatusError
    from mmsgen.core.interface import STATUS
    p = bike.parameters()
    x = bike.initial_state({"V0y": 3.0})
    with pytest.raises(StatusError) as err:
        bike.contacts_valid(x, np.zeros(bike.nin), p, [0.8, float("nan")])
    assert err.value.status == STATUS["MMS_ERR_ARGUMENT"]
    assert list(bike.contacts_valid(x, np.zeros(bike.nin), p, [0.8, -1.0])) == [1, 1]
