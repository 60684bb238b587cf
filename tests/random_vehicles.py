"""Random small vehicles for the property test: trees of 1-5 bodies on revolute joints, 1-4
wheels or supports, random valid inertias (principal moments from second moments p, q, r > 0:
Ixx = q + r, Iyy = p + r, Izz = p + q, so every triangle inequality holds), written as model files
the way a user would write them."""
from __future__ import annotations

import numpy as np

AXES = {"x": [1, 0, 0], "y": [0, 1, 0], "z": [0, 0, 1]}
WHEEL_ROTATION = "[[1, 0, 0], [0, 0, 1], [0, -1, 0]]"      # the child's z (its joint axis) along the parent's y


def _inertia(rng, scale):
    p, q, r = rng.uniform(0.05, 1.0, 3) * scale
    return f"[[{q + r:.6g}, 0, 0], [0, {p + r:.6g}, 0], [0, 0, {p + q:.6g}]]"


def vehicle(seed: int) -> str:
    """The text of a random model file."""
    rng = np.random.default_rng(seed)
    n_bodies = int(rng.integers(1, 6))
    n_contacts = int(rng.integers(1, 5))
    lines = [f"name: random{seed}", f"description: random vehicle {seed}", "parameters:",
             "  g: {value: 9.81, unit: m/s^2, description: gravity}", "gravity: g",
             "ground: {up: z, forward: x}", "reference: {up: z, forward: x}", "bodies:"]
    m0 = rng.uniform(1, 20)
    lines += ["  - name: b0", f"    mass: {m0:.6g}", f"    com: [{rng.uniform(-0.2, 0.2):.4g}, 0, {rng.uniform(0, 0.5):.4g}]",
              f"    inertia: {_inertia(rng, m0 * 0.1)}"]
    wheels = []                       # (body name, radius)
    for k in range(1, n_bodies):
        parent = int(rng.integers(0, k))
        wheel = rng.random() < 0.6 and parent == 0
        mass = rng.uniform(0.2, 5)
        lines += [f"  - name: b{k}", f"    parent: b{parent}", "    joint:", "      type: revolute",
                  f"      coordinate: r{k}"]
        if wheel:
            radius = rng.uniform(0.1, 0.5)
            x = rng.uniform(-1, 1)
            y = rng.choice([-1, 1]) * rng.uniform(0, 0.4)
            lines += [f"      origin: [{x:.4g}, {y:.4g}, 0]", f"      rotation: {WHEEL_ROTATION}", "      axis: z"]
            wheels.append((f"b{k}", radius))
            inertia = f"[[{0.26 * mass * radius ** 2:.6g}, 0, 0], [0, {0.26 * mass * radius ** 2:.6g}, 0], " \
                      f"[0, 0, {0.5 * mass * radius ** 2:.6g}]]"      # a disc of some thickness
            lines += [f"    mass: {mass:.6g}", f"    inertia: {inertia}"]
        else:
            axis = str(rng.choice(list(AXES)))
            lines += [f"      origin: [{rng.uniform(-0.5, 0.5):.4g}, {rng.uniform(-0.3, 0.3):.4g}, "
                      f"{rng.uniform(0, 0.6):.4g}]", f"      axis: {axis}"]
            if rng.random() < 0.5:
                lines += [f"      spring: {{stiffness: {rng.uniform(1, 50):.4g}}}", f"      damper: {rng.uniform(0, 2):.4g}"]
            lines += [f"    mass: {mass:.6g}", f"    com: [{rng.uniform(-0.2, 0.2):.4g}, 0, {rng.uniform(0, 0.3):.4g}]",
                      f"    inertia: {_inertia(rng, mass * 0.05)}"]
    lines.append("contacts:")
    used = set()
    for c in range(n_contacts):
        kind = rng.choice(["wheel", "wheel", "sphere", "support", "skate"])
        if kind == "wheel" and len(used) < len(wheels):
            body, radius = next(w for w in wheels if w[0] not in used)
            used.add(body)
            lines.append(f"  - {{name: c{c}, type: disc_wheel, body: {body}, radius: {radius:.4g}}}")
        elif kind == "sphere":
            lines.append(f"  - {{name: c{c}, type: sphere, body: b0, radius: {rng.uniform(0.05, 0.3):.4g}, "
                         f"center: [{rng.uniform(-1, 1):.4g}, {rng.uniform(-0.5, 0.5):.4g}, 0]}}")
        elif kind == "skate":
            a = rng.uniform(0, np.pi)
            lines.append(f"  - {{name: c{c}, type: skate, body: b0, point: [{rng.uniform(-1, 1):.4g}, "
                         f"{rng.uniform(-0.5, 0.5):.4g}, 0], direction: [{np.cos(a):.17g}, {np.sin(a):.17g}, 0]}}")
        else:
            lines.append(f"  - {{name: c{c}, type: point_support, body: b0, point: [{rng.uniform(-1, 1):.4g}, "
                         f"{rng.uniform(-0.5, 0.5):.4g}, {rng.uniform(-0.3, 0):.4g}]}}")
    return "\n".join(lines) + "\n"


def chain_vehicle(seed: int) -> str:
    """The text of a random model file: a rolling disc, a ball or a sleigh on a skate carrying a chain
    of 2 to 10 small links on revolute joints of random axes (each link on the previous one, or now
    and then on the base), the reference body's axes sometimes laying the disc flat at the nominal
    attitude (which must be refused in words, never an internal error)."""
    rng = np.random.default_rng(10_000 + seed)
    base = ("disc", "sphere", "skate")[seed % 3]
    n_links = int(rng.integers(2, 11))
    flat = base == "disc" and rng.random() < 0.25
    reference = "{up: z, forward: x}" if (base != "disc" or flat) else "{up: x, forward: y}"
    lines = [f"name: chain{seed}", f"description: a {base} carrying {n_links} links", "parameters:",
             "  r: {value: 0.2, unit: m, description: radius of the base}",
             "  g: {value: 9.81, unit: m/s^2, description: gravity}", "gravity: g",
             "ground: {up: z, forward: x}", f"reference: {reference}", "bodies:", "  - name: base",
             f"    mass: {rng.uniform(1, 5):.4g}"]
    if base == "disc":
        lines += ["    inertia: [[0.01, 0, 0], [0, 0.01, 0], [0, 0, 0.02]]"]
    else:
        lines += [f"    com: [0, 0, {0.0 if base == 'sphere' else rng.uniform(0, 0.2):.4g}]",
                  f"    inertia: {_inertia(rng, 0.2)}"]
    for k in range(1, n_links + 1):
        parent = "base" if k == 1 or rng.random() < 0.2 else f"l{k - 1}"
        o = rng.uniform(-0.05, 0.05, 3)
        lines += [f"  - name: l{k}", f"    parent: {parent}",
                  f"    joint: {{type: revolute, coordinate: a{k}, origin: [{o[0]:.3g}, {o[1]:.3g}, {o[2]:.3g}], "
                  f"axis: {rng.choice(list(AXES))}}}",
                  f"    mass: {rng.uniform(0.005, 0.05):.3g}", f"    com: [{rng.uniform(0, 0.03):.3g}, 0, 0]",
                  f"    inertia: {_inertia(rng, 1e-5)}"]
    lines.append("contacts:")
    if base == "disc":
        lines.append("  - {name: rim, type: disc_wheel, body: base, radius: r, axis: z}")
    elif base == "sphere":
        lines.append("  - {name: ball, type: sphere, body: base, radius: r}")
    else:
        lines += ["  - {name: blade, type: skate, body: base, point: [0.3, 0, 0], direction: [1, 0, 0]}",
                  "  - {name: foot_l, type: point_support, body: base, point: [-0.2, 0.2, 0]}",
                  "  - {name: foot_r, type: point_support, body: base, point: [-0.2, -0.2, 0]}"]
    return "\n".join(lines) + "\n"


def run_cli(args) -> tuple[int, str]:
    """mmsgen's command line in this process (as `mmsgen ARGS` runs it): (exit status, stderr + stdout)."""
    import contextlib
    import io

    from mmsgen.cli import main
    out, err = io.StringIO(), io.StringIO()
    code = 0
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            main([str(a) for a in args])
        except SystemExit as e:
            code = e.code if isinstance(e.code, int) else 1
    return code, err.getvalue() + out.getvalue()
