"""The ``mmsgen`` command line: thin commands composing load -> generate -> compile -> analyse.

Bad input never shows a traceback: model errors print ``file:line:column: field: message``, usage
errors one line, both with exit status 2.
"""
from __future__ import annotations

import contextlib
import math
import json
import os
import sys
import textwrap
import time
import warnings

import click

from mmsgen import __version__
from mmsgen.model.specs import assignments, speeds as speed_values
from mmsgen.core.errors import ModelError


class Progress:
    def __init__(self, quiet: bool):
        self.quiet = quiet
        self.t0 = time.perf_counter()

    def __call__(self, stage, seconds):
        """A stage of the generation and its time; nothing on a cache hit (the files were made before:
        there is no stage to time)."""
        if not self.quiet and stage != "cached":
            click.echo(f"  {stage:<14s} {seconds:7.2f} s", err=True)

    def say(self, text):
        if not self.quiet:
            click.echo(text, err=True)


def say_implausible_angles(model, overrides: dict) -> None:
    """A warning, even with -q, for each angle parameter given a value beyond a turn (degrees?)."""
    from mmsgen.model.validity import implausible_angles
    for text in implausible_angles(model, overrides):
        click.echo(f"mmsgen: warning: -p {text}", err=True)


def _open(model_path, quiet, p_items=(), jacobians=False):
    from mmsgen import api
    overrides = assignments(p_items, "-p")
    prog = Progress(quiet)
    model = api.load(model_path)
    api.check_parameters(model, overrides)       # as the loader checks the file's own values
    say_implausible_angles(model, overrides)
    prog.say(f"mmsgen {__version__}: {model.name}")
    gen = api.generate(model, progress=prog, jacobians=jacobians)
    cm = api.compile(gen, model)
    p = cm.parameters(overrides)
    return model, cm, p


EXIT_CODES = [
    (0, "success"),
    (1, "`mmsgen check` found a difference (the diff is on stdout)"),
    (2, "bad input: a model, scenario or CSV file, an option or a value (one line naming the file, "
        "line and field, or the option)"),
    (3, "numerical failure: a step, projection or solve failed (the steps before it are written, the "
        "cause named)"),
    (70, "internal error: a bug in mmsgen (MMSGEN_DEBUG=1 shows the traceback; please report it)"),
]

EPILOG = ("\b\nExit status:\n" + "\n".join(textwrap.fill(text, 76, initial_indent=f"  {code:<4d}",
                                                            subsequent_indent=" " * 6) for code, text in EXIT_CODES)
          + "\n\n\b\nShell completion (bash; zsh and fish likewise):\n"
            "  eval \"$(_MMSGEN_COMPLETE=bash_source mmsgen)\"")

# Old spellings of options, still taken for one release and hidden from --help: command -> old -> new.
OLD_SPELLINGS = {
    "simulate": {"--t-end": "--duration"},
    "eig": {"--speeds": "--speed"},
    "sweep": {"--speeds": "--speed", "--fixed": "--initial", "--init": "--initial-dist"},
}


class Option(click.Option):
    """A click option whose old spellings (OLD_SPELLINGS) still parse but are not shown in --help."""

    def get_help_record(self, ctx):
        old = OLD_SPELLINGS.get(ctx.info_name, {})
        shown, self.opts = self.opts, [o for o in self.opts if o not in old]
        try:
            return super().get_help_record(ctx)
        finally:
            self.opts = shown


def option(*decls, **kw):
    return click.option(*decls, cls=Option, **kw)


def quiet_option(f):
    return click.option("-q", "--quiet", is_flag=True, help="No progress output on stderr (warnings and errors "
                        "are still printed).")(f)


def params_option(help_text="Override a parameter (repeatable)."):
    return click.option("-p", "--param", "params", multiple=True, metavar="NAME=VALUE", help=help_text)


def current_spellings(command, names) -> list:
    """Click's suggestions for a misspelled option with each old spelling replaced by the current one
    (``--sped`` suggested the old ``--speeds`` beside ``--speed``)."""
    old = OLD_SPELLINGS.get(command, {})
    return list(dict.fromkeys(old.get(n, n) for n in names))


def _note_old_spellings(argv) -> None:
    """One line on stderr for each old option spelling used: it still works, for one release."""
    old = OLD_SPELLINGS.get(argv[0], {}) if argv else {}
    for arg in argv[1:]:
        name = arg.split("=", 1)[0]
        if name in old:
            click.echo(f"mmsgen: note: {argv[0]} {name} is now {old[name]} (the old spelling goes in the next "
                       "release)", err=True)


@click.group(context_settings={"help_option_names": ["-h", "--help"]}, epilog=EPILOG)
@click.version_option(__version__, "-V", "--version", prog_name="mmsgen", help="Print the version and exit.")
def cli():
    """Symbolic dynamics of mobile multibody systems with persistent contacts, emitted as C.

    A model file (YAML: bodies, joints, contacts, parameters) becomes standalone C99 with steppers;
    the other commands compile it on the fly, simulate, linearise and sweep. `mmsgen COMMAND --help`
    for each command's options.
    """


def speed_label(model) -> str:
    """The forward speed in the model's terms (analysis.summary.speed_label)."""
    from mmsgen.analysis.summary import speed_label as label
    return label(model)


def _require_speed(model, model_path, speeds) -> None:
    """A model that declares no speed velocity is linearised at rest only."""
    if model.speed is None and any(v != 0 for v in speeds):
        raise click.UsageError(f"{model_path}: the model declares no 'speed' velocity, so only speed 0 (rest) "
                               "can be analysed (--speed 0)")


@cli.command()
@click.argument("model_path", metavar="MODEL.yaml", type=click.Path(dir_okay=False))
@click.option("-o", "--output", "out_dir", required=True, type=click.Path(file_okay=False), help="Directory for the C files.")
@click.option("--prefix", default=None, help="Name of the emitted files and prefix of every symbol (default: the model name).")
@click.option("--real", type=click.Choice(["double", "float"]), default="double", show_default=True,
              help="Real type of the emitted C; literals, math functions and tolerances follow it.")
@click.option("--fold-parameters", is_flag=True,
              help="Bake the default parameter values into the C (firmware that never changes them); p is then ignored.")
@click.option("--jacobians", is_flag=True, help="Also emit <prefix>_jacobian: exact d xdot/dx and d xdot/du.")
@click.option("--reduction", type=click.Choice(["auto", "tree", "dense"]), default="auto", show_default=True,
              help="The reduction on the contacts' kernel: recursions over the tree (linear in the bodies), a dense "
                   "LU, or whichever suits the model.")
@click.option("--no-cse", is_flag=True, help="Skip common-subexpression elimination.")
@click.option("--force", is_flag=True, help="Replace a .c or .h in DIR that mmsgen did not write (or that was edited since).")
@quiet_option
def generate(model_path, out_dir, prefix, real, fold_parameters, jacobians, reduction, no_cse, force, quiet):
    """Write the C of MODEL.yaml into DIR (<prefix>.h and <prefix>.c)."""
    from mmsgen import api
    from mmsgen.codegen.emit import c_identifier_upper
    if prefix is not None and (not prefix.isidentifier() or not prefix.isascii()):
        raise click.UsageError(f"--prefix '{prefix}' must be a C identifier")
    prog = Progress(quiet)
    model = api.load(model_path)
    prog.say(f"mmsgen {__version__}: generating {model.name}")
    gen = api.generate(model, out_dir=out_dir, prefix=prefix, use_cse=not no_cse, progress=prog, real=real,
                       fold_parameters=fold_parameters, jacobians=jacobians, force=force, reduction=reduction)
    ops = gen.interface.ops
    prog.say(f"  wrote {gen.header} and {gen.source}; rhs {ops['rhs']} operations "
             f"({c_identifier_upper(gen.prefix)}_NX = {gen.interface.sizes.nx})")


@cli.command()
@click.argument("model_path", metavar="MODEL.yaml", type=click.Path(dir_okay=False))
@click.option("-o", "--output", "out", required=True, type=click.Path(dir_okay=False),
              help="The Python module to write (model.py).")
@click.option("--prefix", default=None, help="Prefix of the functions' names, as the C's (default: the model name).")
@click.option("--reduction", type=click.Choice(["auto", "tree", "dense"]), default="auto", show_default=True,
              help="How section 5 is carried out, as for generate.")
@click.option("--no-cse", is_flag=True, help="Skip common-subexpression elimination.")
@click.option("--force", is_flag=True, help="Replace a file at OUT that mmsgen did not write (or that was edited since).")
@quiet_option
def casadi(model_path, out, prefix, reduction, no_cse, force, quiet):
    """Write MODEL.yaml's CasADi functions into OUT, a Python module.

    The same expressions as the C after the same CSE, named like the C functions (<prefix>_rhs,
    <prefix>_dynamics, <prefix>_mass_matrix, <prefix>_bias, <prefix>_input_map, <prefix>_residuals,
    <prefix>_energy, <prefix>_outputs, and <prefix>_conditions: the C's run-time checks), with the
    parameters as an input. Importing it needs CasADi: pip install 'mmsgen[control]'."""
    from mmsgen import api
    if prefix is not None and (not prefix.isidentifier() or not prefix.isascii()):
        raise click.UsageError(f"--prefix '{prefix}' must be a C identifier")
    prog = Progress(quiet)
    model = api.load(model_path)
    prog.say(f"mmsgen {__version__}: exporting {model.name} to CasADi")
    export = api.export_casadi(model, out, prefix=prefix, use_cse=not no_cse, reduction=reduction, force=force,
                               progress=prog)
    prog.say(f"  wrote {export.path}: import it and call {export.prefix}_rhs(x, u, p)")


@cli.command()
@click.argument("model_path", metavar="MODEL.yaml", type=click.Path(dir_okay=False))
@click.argument("directory", metavar="DIR", type=click.Path(file_okay=False))
@click.option("--prefix", default=None, help="Prefix the files were generated with (default: the model name).")
@click.option("--real", type=click.Choice(["double", "float"]), default="double", show_default=True,
              help="Real type the files were generated with (generate --real).")
def check(model_path, directory, prefix, real):
    """Exit 0 if DIR holds what `generate` emits now, 1 with a unified diff if not (2 if DIR does not exist)."""
    import difflib
    from pathlib import Path
    from mmsgen import api
    from mmsgen.core.files import FileProblem, read_bounded
    model = api.load(model_path)
    if not Path(directory).is_dir():        # the message of every file mmsgen cannot read
        raise FileProblem(directory, "cannot read directory: " + ("not a directory" if Path(directory).exists()
                                                                  else "No such file or directory"))
    gen = api.generate(model, prefix=prefix, real=real)
    stale = False
    for ext in ("h", "c"):
        name = f"{gen.prefix}.{ext}"
        fresh = (gen.directory / name).read_text()
        target = Path(directory) / name
        old = read_bounded(target, 64 << 20).decode("utf-8", errors="replace") if target.exists() else ""
        if old != fresh:
            stale = True
            diff = difflib.unified_diff(old.splitlines(True), fresh.splitlines(True), str(target),
                                        f"mmsgen generate {model_path}")
            sys.stdout.writelines(diff)
    if stale:
        click.echo(f"mmsgen: {directory} is stale; update with: mmsgen generate {model_path} -o {directory}"
                   + (f" --prefix {prefix}" if prefix else "") + (" --real float" if real == "float" else ""), err=True)
        sys.exit(1)
    click.echo(f"{directory}: up to date with {model_path}", err=True)


@cli.command()
@click.argument("model_path", metavar="MODEL.yaml", type=click.Path(dir_okay=False))
def info(model_path):
    """Bodies, joints, contacts, constraints and their rank, degrees of freedom, state layout."""
    from mmsgen import api
    from mmsgen.analysis.summary import model_summary
    from mmsgen.core.text import terminal_text
    for line in model_summary(api.load(model_path)):
        click.echo(terminal_text(line))             # the model's text reaches the terminal escaped


def _friction_overrides(items) -> dict:
    """--friction MU (every contact) or CONTACT=MU."""
    from mmsgen import api
    out = {}
    for item in items:
        if "=" in item:
            out.update(assignments([item], "--friction"))
            continue
        try:
            out["*"] = float(item)
        except ValueError:
            raise api.UsageError(f"--friction {item!r}: expected MU or CONTACT=MU") from None
    return out


@cli.command()
@click.argument("model_path", metavar="MODEL.yaml", type=click.Path(dir_okay=False))
@option("--duration", "--t-end", "t_end", type=float, required=True, help="Length of the run (s).")
@click.option("--dt", type=float, required=True, help="Fixed step (s); with --rtol, the output interval.")
@click.option("--stepper", type=click.Choice(["rk4", "abm"]), default="rk4", show_default=True,
              help="rk4: classic Runge-Kutta; abm: Adams-Bashforth-Moulton predictor-corrector.")
@params_option()
@click.option("-i", "--initial", "initial", multiple=True, metavar="NAME=VALUE",
              help="Initial value: an independent velocity, a joint angle, or x, y, yaw, roll, pitch of the "
                   "reference body (repeatable; `mmsgen info` lists them).")
@click.option("-u", "--input", "inputs", multiple=True, metavar="NAME=VALUE",
              help="Constant joint torque (e.g. tau_r1=0.1; repeatable).")
@click.option("-o", "--output", "out", required=True, type=click.Path(dir_okay=False),
              help="CSV file of the run: one row a step (state, energy, residuals, multipliers, outputs).")
@click.option("--every", type=int, default=1, show_default=True, help="Write every k-th step.")
@click.option("--rtol", type=float, default=None,
              help="Error-controlled integration (Dormand-Prince 5(4)) to this relative tolerance; --dt is "
                   "then the output interval and --stepper is not used.")
@click.option("--atol", type=float, default=None, help="Absolute tolerance with --rtol (default: --rtol).")
@click.option("--stop-at", "stop_at", multiple=True, metavar="EVENT",
              help="End the run at the first EVENT, located to ~1e-12 s: liftoff (a normal force reaches zero), "
                   "slip (a contact leaves its friction cone), NAME=VALUE or |NAME|=VALUE (an output reaches a "
                   "bound, e.g. '|roll|=1').")
@click.option("--friction", "friction", multiple=True, metavar="MU|CONTACT=MU",
              help="Coulomb coefficient of every contact, or of one; the run then reports slip (the model's "
                   "own 'friction' fields otherwise).")
@click.option("--force", is_flag=True, help="Replace a file at OUT.csv (or its .json) that is not a run mmsgen wrote.")
@quiet_option
def simulate(model_path, t_end, dt, stepper, params, initial, inputs, out, every, rtol, atol, stop_at, friction,
             force, quiet):
    """Simulate with the emitted stepper and write a CSV (state, energy, residuals, multipliers, outputs,
    normal forces, and a 'valid' flag: 0 where the persistent-contact model stops being physics)."""
    from mmsgen import api
    from mmsgen.runtime import events
    from mmsgen.runtime import run as run_pipeline
    if not (dt > 0 and t_end > 0 and t_end / dt <= 1e7):
        raise click.UsageError("need --dt > 0, --duration > 0 and at most 1e7 steps")
    if every < 1:
        raise click.UsageError("--every must be at least 1")
    api.steps_for(t_end, dt, names=("--duration", "--dt"))
    if rtol is not None and not (0 < rtol < 1) or atol is not None and (rtol is None or not atol >= 0):
        raise click.UsageError("--rtol must lie in (0, 1), and --atol (with --rtol) must be >= 0")
    given = assignments(initial, "-i")                # every value checked before any work
    given_inputs = assignments(inputs, "-u")
    model, cm, p = _open(model_path, quiet, params)
    x0 = cm.initial_state(given, p)
    for warning in cm.initial_adjustments(given, x0, p):      # never a value silently not taken
        click.echo(f"mmsgen: warning: -i {warning}", err=True)
    import numpy as np
    u = np.zeros(cm.nin)
    for name, value in given_inputs.items():
        names = cm.interface.inputs
        if name not in names:
            raise api.UsageError(f"unknown input '{name}' (inputs: {', '.join(names)})")
        u[names.index(name)] = value
    mu = cm.friction(_friction_overrides(friction))
    try:
        specs = [events.parse(e, cm.outputs, mu) for e in stop_at]
    except events.EventError as e:
        raise api.UsageError(f"--stop-at: {e}") from None
    sim = run_pipeline.simulation(cm, x0, t_end, dt, stepper, u, p, rtol, atol, specs, mu, every)
    cols, lost, flags, stopped, failure = sim.cols, sim.lost, sim.flags, sim.stopped, sim.failure
    run_pipeline.written(out, cm, p, cols, force=force)
    if failure is not None:           # one line: the cause, where, and since when the model was not physics
        raise api.StatusError("simulate", failure.status, message=(
            f"the {'adaptive' if rtol is not None else stepper} step from t = {failure.t[-1]:.6g} s failed: "
            f"{api.status_text(failure.status, cm.interface)}; there "
            f"{api.describe_state(cm, failure.xs[-1], p)}; wrote the {len(failure.t) - 1} steps before it to {out}"
            + (f"; the persistent-contact model had stopped being physics at t = {lost[0].t:.10g} s "
               f"({lost[0].what})" if lost else ""))) from None
    if lost:                          # even with -q: never a run past its validity without a word
        click.echo(f"mmsgen: warning: {events.report(lost, flags, f'rows in {out}')}", err=True)
    if stopped and not quiet:
        click.echo(f"  stopped: {stopped[0]} (--stop-at {stopped[0].spec.text})", err=True)
    if not quiet:
        what, balance, hol = run_pipeline.balance(cm, cols, u, p)
        steps = (f"{cm.last_stats[0]} adaptive steps, {cm.last_stats[1]} rejected, rtol {rtol:g}" if rtol is not None
                 else f"{sim.steps} {stepper} steps" + (f" of the {sim.planned} asked" if sim.steps < sim.planned else ""))
        click.echo(f"  simulated {sim.end:.10g} s in {sim.seconds:.3f} s ({steps}); "
                   f"{what} {balance:.2e}, max height residual {hol:.1e} m; "
                   + ("contacts valid throughout" if not lost else f"contacts valid until t = {lost[0].t:.10g} s")
                   + f"; wrote {out}", err=True)


@cli.command()
@click.argument("model_path", metavar="MODEL.yaml", type=click.Path(dir_okay=False))
@option("--speed", "--speeds", "speeds", required=True, metavar="START:STOP:STEP|VALUE",
       help="Forward speeds (a range, or one value): of the declared speed velocity, times its scale if the "
            "model gives one.")
@params_option()
@click.option("--json", "as_json", is_flag=True, help="Print JSON on stdout instead of the table.")
@click.option("--plot", "plot_path", default=None, type=click.Path(dir_okay=False),
              help="Write real and imaginary parts against speed, the stable range shaded (PNG).")
@quiet_option
def eig(model_path, speeds, params, as_json, plot_path, quiet):
    """Eigenvalues of the linearised reduced dynamics about steady upright straight running."""
    from mmsgen.analysis import linear
    grid = speed_values(speeds)
    model, cm, p = _open(model_path, quiet or as_json, params)
    _require_speed(model, model_path, grid)
    with unsteady_reported():
        evs, bounds, ranges, neutral = linear.stability(cm, grid, p)
    if plot_path:
        from mmsgen.analysis import plots
        plots.eigen_figure(grid, evs, ranges, plot_path, title=f"{model.name}: eigenvalues against speed",
                           speed_name=speed_label(model))
    if as_json:
        click.echo(json.dumps({"speeds": grid,
                               "eigenvalues": [[[float(e.real), float(e.imag)] for e in ev] for ev in evs],
                               "stability_boundaries": bounds, "stable_ranges": ranges,
                               "neutral_ranges": neutral}))
        return
    for line in linear.stability_report(grid, evs, bounds, ranges, neutral, speed_label(model)):
        click.echo(line)


@contextlib.contextmanager
def unsteady_reported():
    """Linearisations about a state that is not steady, said once on stderr (never silently)."""
    from mmsgen.analysis.linear import UnsteadyWarning
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", UnsteadyWarning)
        yield
    said = [str(w.message) for w in caught if issubclass(w.category, UnsteadyWarning)]
    for w in caught:
        if not issubclass(w.category, UnsteadyWarning):
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    if said:
        more = f" (and at {len(said) - 1} more speeds examined)" if len(said) > 1 else ""
        click.echo(f"mmsgen: warning: {said[0]}{more}", err=True)


@cli.command()
@click.argument("model_path", metavar="MODEL.yaml", type=click.Path(dir_okay=False))
@click.option("--speed", type=float, required=True, metavar="VALUE",
              help="Forward speed: the declared speed velocity, times its scale if the model gives one.")
@params_option()
@click.option("--outputs", default=None, metavar="Y1,Y2",
              help="Two named outputs for the restricted form (y, ydot); default roll,steer when the model has them.")
@click.option("--json", "as_json", is_flag=True, help="Print JSON on stdout instead of the matrices.")
@click.option("--discrete", "dt", type=float, default=None, metavar="DT",
              help="Also the exact derivative (Ad, Bd) of one fixed step of DT seconds of the emitted stepper "
                   "from the steady state, in the full state (for MPC; the model is generated with --jacobians).")
@click.option("--stepper", type=click.Choice(["rk4", "abm"]), default="rk4", show_default=True,
              help="The stepper of --discrete (abm: its step once its history holds the steady state's rates).")
@quiet_option
def linearize(model_path, speed, params, outputs, as_json, dt, stepper, quiet):
    """State-space (A, B) of the reduced dynamics about steady upright straight running: in the
    model's minimal coordinates, and restricted to two named outputs and their rates; with
    --discrete, also the exact derivative of one step of the emitted stepper."""
    from mmsgen.analysis import linear
    if dt is not None and not (math.isfinite(dt) and dt > 0):
        raise click.UsageError(f"--discrete {dt:g}: the step must be a positive number of seconds")
    model, cm, p = _open(model_path, quiet or as_json, params, jacobians=dt is not None)
    _require_speed(model, model_path, [speed])
    with unsteady_reported():
        A, B, names, inputs = linear.state_space(cm, speed, p)
    result = {"speed": speed, "minimal": {"states": names, "inputs": inputs, "A": A.tolist(), "B": B.tolist()}}
    if dt is not None:
        x0, Ad, Bd = linear.discrete_step(cm, speed, dt, p, stepper)
        result["discrete"] = {"dt": dt, "stepper": stepper, "states": list(cm.states), "inputs": inputs,
                              "x0": x0.tolist(), "A": Ad.tolist(), "B": Bd.tolist()}
    if outputs is None:
        outs = ["roll", "steer"] if {"roll", "steer"} <= set(cm.outputs) else []
    else:
        outs = [o.strip() for o in outputs.split(",") if o.strip()]
        unknown = [o for o in outs if o not in cm.outputs]
        if unknown:
            raise click.UsageError(f"unknown output '{unknown[0]}' (outputs: {', '.join(cm.outputs)})")
    result["restricted"] = None
    if outs:
        import numpy as np
        try:
            Ar, Br, rn, _ = linear.restricted_state_space(cm, speed, p, outs)
            result["restricted"] = {"states": rn, "inputs": inputs, "A": Ar.tolist(), "B": Br.tolist()}
        except (ValueError, np.linalg.LinAlgError) as exc:
            if outputs is not None and not as_json:     # by default it is offered only where it fits
                click.echo(f"mmsgen: note: no restricted form in ({', '.join(outs)}) and their rates: {exc}",
                           err=True)
    if as_json:
        click.echo(json.dumps(result))
        return
    for line in linear.state_space_report(result):
        click.echo(line)


@cli.command("import-urdf")
@click.argument("urdf_path", metavar="ROBOT.urdf", type=click.Path(dir_okay=False))
@click.option("--overlay", "overlay", required=True, type=click.Path(dir_okay=False), metavar="CONTACTS.yaml",
              help="What URDF cannot say: the contacts with the ground (link, type, radius, axis), the base link, "
                   "dropped links, couplings, independent velocities, speed, outputs (docs/urdf.md).")
@click.option("-o", "--output", "out", required=True, type=click.Path(dir_okay=False), metavar="MODEL.yaml",
              help="The mmsgen model to write.")
@click.option("--force", is_flag=True, help="Replace a file at MODEL.yaml that import-urdf did not write.")
@quiet_option
def import_urdf(urdf_path, overlay, out, force, quiet):
    """Write an mmsgen model from a URDF robot (links, inertials, revolute, continuous, prismatic and
    fixed joints) and an overlay naming its contacts with the ground; the model is loaded once to
    check it."""
    from pathlib import Path
    from mmsgen import api
    from mmsgen.model import urdf as urdf_mod
    from mmsgen.core.files import FileProblem, atomic_write, starts_with
    text = urdf_mod.import_urdf(urdf_path, overlay)
    target = Path(out)
    if target.is_dir():
        raise FileProblem(target, "is a directory")
    if target.exists() and not force and not starts_with(target, b"# Imported by mmsgen import-urdf"):
        raise FileProblem(target, "exists and was not written by mmsgen import-urdf (--force replaces it)")
    try:
        model = api.load_text(text, target)       # checked whole before anything is written
    except ModelError as exc:                     # said at the overlay's line where the overlay gave it
        at = urdf_mod.overlay_location(overlay, exc.field) if exc.field else None
        if at is None:
            raise
        message = exc.message.removesuffix(" (in the model that would be written; nothing was written)")
        raise ModelError(str(overlay), *at, exc.field, f"{message} (in the model import-urdf writes from this "
                                                      f"overlay; nothing was written)") from None
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise FileProblem(target.parent, f"cannot create directory: {exc.strerror or exc}") from None
    atomic_write(target, text.encode())
    if not quiet:
        click.echo(f"mmsgen {__version__}: wrote {target}: {len(model.bodies)} bodies, {model.n_joints} joints, "
                   f"{len(model.contacts)} contacts", err=True)


@cli.command()
@click.argument("model_path", metavar="MODEL.yaml", type=click.Path(dir_okay=False))
@click.option("-o", "--output", "out", required=True, type=click.Path(dir_okay=False), metavar="MODEL.fmu",
              help="The FMU to write (FMI 2.0, Model Exchange and Co-Simulation).")
@params_option("A parameter's start value in the FMU (repeatable; the FMU's user can still change it).")
@click.option("--stepper", type=click.Choice(sorted(["rk4", "abm", "adaptive"])), default="rk4", show_default=True,
              help="Co-simulation's default stepper (the FMU's solver.stepper): rk4, abm (predictor-corrector) "
                   "or adaptive (Dormand-Prince 5(4) to solver.rtol).")
@click.option("--rtol", type=float, default=1e-8, show_default=True,
              help="Default tolerances of the adaptive stepper (solver.rtol and solver.atol).")
@click.option("--jacobians", is_flag=True,
              help="Generate the model with its exact Jacobians and offer fmi2GetDirectionalDerivative (of the state "
                   "derivatives and outputs by the states and inputs).")
@click.option("--force", is_flag=True, help="Replace a file at MODEL.fmu that is not an FMU mmsgen wrote.")
@quiet_option
def fmu(model_path, out, params, stepper, rtol, jacobians, force, quiet):
    """Pack MODEL.yaml as an FMI 2.0 FMU (Model Exchange and Co-Simulation): the emitted C, its FMI
    interface and a binary for this platform; every parameter, initial value, input torque, named
    output, multiplier and normal force is a variable of the FMU (docs/fmu.md)."""
    from mmsgen import api
    from mmsgen.export import fmu as fmu_mod
    if not 0 < rtol < 1:
        raise click.UsageError("--rtol must lie in (0, 1)")
    prog = Progress(quiet)
    model = api.load(model_path)
    overrides = assignments(params, "-p")
    api.check_parameters(model, overrides)
    say_implausible_angles(model, overrides)
    prog.say(f"mmsgen {__version__}: FMU of {model.name}")
    gen = api.generate(model, progress=prog, jacobians=jacobians)
    path = fmu_mod.write_fmu(out, gen, model, start=overrides, stepper=stepper, rtol=rtol, force=force)
    prog.say(f"  wrote {path} (FMI 2.0, Model Exchange and Co-Simulation, binary for {fmu_mod.fmi_platform()})")


@cli.command()
@click.argument("csv_path", metavar="RUN.csv", type=click.Path(dir_okay=False))
@click.option("-o", "--output", "out", required=True, type=click.Path(dir_okay=False), metavar="RUN.html",
              help="The page to write: one self-contained HTML file (no network needed).")
@click.option("--model", "model_path", default=None, type=click.Path(dir_okay=False), metavar="MODEL.yaml",
              help="The run's model, for a CSV without the run description simulate writes beside it.")
@params_option("With --model: a parameter value the run used (repeatable).")
@click.option("--force", is_flag=True, help="Replace a file at RUN.html that is not a view mmsgen wrote.")
@quiet_option
def view(csv_path, out, model_path, params, force, quiet):
    """Write a 3D view of a run: a page that plays RUN.csv in the browser (bodies, wheels, the ground
    and the contact paths; a time slider, play and pause, a speed, a camera following the vehicle)."""
    from mmsgen.export import view as view_mod
    overrides = assignments(params, "-p")
    if overrides and model_path is None:
        raise click.UsageError("-p sets the parameters of --model: give the model too")
    model = None
    if model_path is not None:
        from mmsgen import api           # the derivation's imports only where a model is read
        model = api.load(model_path)
        api.check_parameters(model, overrides)
    path = view_mod.write_view(csv_path, out, model=model, overrides=overrides, force=force)
    if not quiet:
        click.echo(f"wrote {path}: open it in a browser", err=True)


@cli.command()
@click.argument("scenario_path", metavar="SCENARIO.yaml", type=click.Path(dir_okay=False))
@click.option("-o", "--output", "out_dir", required=True, type=click.Path(file_okay=False), help="Directory for the CSV and plots.")
@click.option("--no-plots", is_flag=True, help="Write the CSV only.")
@click.option("--view", "with_view", is_flag=True, help="Also write OUT/<name>.html, the run's 3D view (as mmsgen view).")
@click.option("--force", is_flag=True, help="Replace files in OUT that are not the run's CSV, description or view.")
@quiet_option
def run(scenario_path, out_dir, no_plots, with_view, force, quiet):
    """Run a scenario entirely in C (input laws and stepper); write OUT/<name>.csv and its figures."""
    from pathlib import Path
    from mmsgen import api
    from mmsgen.analysis import plots
    from mmsgen.model.scenario import load_scenario
    from mmsgen.runtime import run as run_pipeline
    prog = Progress(quiet)
    sc = load_scenario(scenario_path)
    model = api.load(sc.model_path)
    prog.say(f"mmsgen {__version__}: scenario {sc.name} on {model.name}")
    gen = api.generate(model, scenario=sc, progress=prog)
    cm = api.compile(gen, model)
    p = cm.parameters(sc.parameters)
    cols, lost, flags, elapsed = run_pipeline.scenario_run(cm, sc, p)
    out = Path(out_dir)
    description = run_pipeline.written(out / f"{sc.name}.csv", cm, p, cols, force=force)
    files = []
    if not no_plots:
        standing = {k: float(cols[k][0]) for k in cols if k.startswith("psi")}
        files = plots.run_figures(cols, out, title=sc.name, standing=standing, rates=description["velocities"],
                                  units=description["units"], labels=description["labels"])
    if with_view:
        from mmsgen.export.view import write_view
        page = write_view(out / f"{sc.name}.csv", out / f"{sc.name}.html", model=model,
                          overrides=dict(zip(cm.param_names, map(float, p))), force=force)
    if lost:                          # even with -q: never a run past its validity without a word
        from mmsgen.runtime.events import report
        csv_path = out / f"{sc.name}.csv"
        click.echo(f"mmsgen: warning: {report(lost, flags, f'rows in {csv_path}')}", err=True)
    prog.say(f"  ran {sc.duration:g} s ({len(cols['t']) - 1} {sc.stepper} steps of {sc.step:g} s) in {elapsed * 1e3:.1f} ms; "
             f"wrote {out / (sc.name + '.csv')}" + (f" and {len(files)} figures" if files else "")
             + (f"; the 3D view: {page}" if with_view else ""))


@cli.command()
@click.argument("csv_path", metavar="RUN.csv", type=click.Path(dir_okay=False))
@click.option("-o", "--output", "out_dir", default=None, type=click.Path(file_okay=False),
              help="Directory for the figures (default: next to the CSV).")
def plot(csv_path, out_dir):
    """Draw the figures of a run from its CSV."""
    from pathlib import Path
    from mmsgen.analysis import plots
    from mmsgen.runtime.tables import read_csv, read_run_description
    cols = read_csv(csv_path)                 # a FileProblem for anything that is not a run's table
    if "t" not in cols:
        raise click.UsageError(f"{csv_path}: not a run's CSV (no column 't')")
    standing = {k: float(cols[k][0]) for k in cols if k.startswith("psi")}
    description = read_run_description(csv_path)
    files = plots.run_figures(cols, out_dir or Path(csv_path).parent, title=Path(csv_path).stem, standing=standing,
                              rates=description.get("velocities"), units=description.get("units"),
                              labels=description.get("labels"))
    click.echo(f"wrote {len(files)} figures", err=True)


@cli.command()
@click.argument("model_path", metavar="MODEL.yaml", type=click.Path(dir_okay=False))
@click.option("--grid", "grid", multiple=True, metavar="NAME=START:STOP:STEP",
              help="Sweep a parameter (repeat for a grid; the last varies fastest).")
@option("--speed", "--speeds", "speeds", default=None, metavar="START:STOP:STEP|VALUE",
       help="Eigenvalue mode: the forward speeds (as for eig) at every grid point.")
@option("--initial-dist", "--init", "init", multiple=True, metavar="NAME=normal(mu,sigma)|uniform(a,b)",
       help="Sample mode: draw this initial value per run (repeatable).")
@option("-i", "--initial", "--fixed", "fixed", multiple=True, metavar="NAME=VALUE",
       help="Sample mode: an initial value held fixed (repeatable; as simulate -i).")
@click.option("--samples", type=int, default=0, help="Sample mode: runs per grid point.")
@click.option("--seed", type=int, default=0, show_default=True, help="Seed of the samples' draws.")
@click.option("--duration", type=float, default=5.0, show_default=True, help="Sample mode: length of each run (s).")
@click.option("--dt", type=float, default=0.005, show_default=True, help="Sample mode: fixed step (s).")
@click.option("--stepper", type=click.Choice(["rk4", "abm"]), default="rk4", show_default=True,
              help="Sample mode: rk4 (classic Runge-Kutta) or abm (Adams-Bashforth-Moulton predictor-corrector).")
@click.option("--bound", type=float, default=1.0, show_default=True,
              help="Sample mode: a run falls when |bound output| exceeds this (rad for roll).")
@click.option("--bound-output", default="roll", show_default=True, help="Sample mode: the named output bounded.")
@params_option("Hold a parameter at a value (repeatable).")
@click.option("--scheduler", default=None, metavar="ADDRESS", help="An existing Dask scheduler (tcp://host:port).")
@click.option("--connect-timeout", type=float, default=10.0, show_default=True, help="Seconds to reach --scheduler.")
@click.option("--tls-ca-file", default=None, type=click.Path(dir_okay=False), metavar="PEM",
              help="With --scheduler: the certificate authority of the cluster's TLS (Dask's tls_ca_file).")
@click.option("--tls-cert", default=None, type=click.Path(dir_okay=False), metavar="PEM",
              help="With --scheduler: this client's TLS certificate (Dask's tls_client_cert).")
@click.option("--tls-key", default=None, type=click.Path(dir_okay=False), metavar="PEM",
              help="With --scheduler: this client's TLS key (Dask's tls_client_key).")
@click.option("--dashboard", default=None, metavar="ADDRESS",
              help="Serve the local cluster's Dask dashboard at this address (default: none).")
@click.option("--workers", type=int, default=None, help="Worker processes of the LocalCluster (default: one per core).")
@click.option("--serial", is_flag=True, help="Run in this process, without Dask.")
@click.option("--batch", "batch_size", type=int, default=None, help="Points per task (default: 8 tasks per worker).")
@click.option("-o", "--output", "out_path", required=True, type=click.Path(dir_okay=False),
              help="The table: Parquet, or CSV when it ends in .csv (metadata then in a .json beside it).")
@click.option("--plot", "plot_path", default=None, type=click.Path(dir_okay=False),
              help="Figure: stable-range width (or fraction upright) over one or two swept parameters.")
@quiet_option
def sweep(model_path, grid, speeds, init, fixed, samples, seed, duration, dt, stepper, bound, bound_output, params,
          scheduler, connect_timeout, tls_ca_file, tls_cert, tls_key, dashboard, workers, serial, batch_size, out_path, plot_path, quiet):
    """Eigenvalues over a parameter grid, or runs from sampled initial conditions, on Dask."""
    from mmsgen.analysis import sweep as sw
    from mmsgen.model.specs import distribution, grid_axis
    study = sw.Study(grid=[grid_axis(g) for g in grid], params=assignments(params, "-p"),
                     speeds=speed_values(speeds) if speeds else [],
                     init=[distribution(i) for i in init], fixed=assignments(fixed, "--initial"), samples=samples,
                     seed=seed, duration=duration, step=dt, stepper=stepper, bound=bound, bound_output=bound_output)
    if study.init and speeds:
        raise click.UsageError("--speed (eigenvalue mode) and --initial-dist (sample mode) exclude each other")
    if serial and (scheduler or workers):
        raise click.UsageError("--serial runs without Dask: drop --scheduler and --workers")
    if scheduler and workers:
        raise click.UsageError("--workers sizes a new LocalCluster: drop it with --scheduler")
    tls = {k: v for k, v in (("ca_file", tls_ca_file), ("cert", tls_cert), ("key", tls_key)) if v}
    if tls and not scheduler:
        raise click.UsageError("--tls-ca-file, --tls-cert and --tls-key are for --scheduler (a local cluster makes its own)")
    if dashboard and (scheduler or serial):
        raise click.UsageError("--dashboard is the local cluster's: drop it with --scheduler or --serial")
    if workers is not None and not 1 <= workers <= 256:
        raise click.UsageError("--workers must be between 1 and 256")
    if batch_size is not None and batch_size < 1:
        raise click.UsageError("--batch must be at least 1")
    if plot_path and len(study.grid) not in (1, 2):
        raise click.UsageError("--plot needs one or two --grid parameters")
    sw.check_size(study)                       # before the model is even opened
    model, cm, _ = _open(model_path, quiet)
    sw.check(study, cm)
    spec = sw.ModelSpec.of(cm)
    n_items = study.n_tasks()
    what = "points" if study.mode == "eig" else "runs"
    prog = Progress(quiet)
    last = [0.0]

    def progress(done, total):
        now = time.perf_counter() - prog.t0
        if done == total or now - last[0] > 1.0:
            last[0] = now
            prog.say(f"  sweep          {done}/{total} {what} ({100 * done / total:.0f} %), {now:.1f} s")
    stream = sw.TableStream(study, out_path, sw.metadata(cm, study))     # results to disk as they come
    try:
        outcome = sw.execute(spec, study, batch_size, progress, stream.add, serial=serial, scheduler=scheduler,
                             workers=workers, connect_timeout=connect_timeout, tls=tls, dashboard=dashboard)
    except BaseException:
        stream.discard()
        raise
    path, rows, value = stream.finish()
    if plot_path:
        from mmsgen.analysis import plots
        points = sorted(value)
        label = "width of the stable speed range" if study.mode == "eig" else "fraction of runs that stayed up"
        units = {name: unit for name, _, unit in cm.interface.params}
        axes = [(f"{name} ({units[name]})" if units.get(name) else name, vals) for name, vals in study.grid]
        plots.sweep_figure(axes, [value[pt] for pt in points], plot_path, label, title=model.name)
    rate = outcome.evaluations / outcome.seconds if outcome.seconds > 0 else float("nan")
    prog.say(f"  {n_items} {what} in {outcome.seconds:.2f} s on {outcome.workers} worker(s): "
             f"{rate:,.0f} rhs evaluations/s; wrote {path} ({rows} rows)"
             + (f" and {plot_path}" if plot_path else ""))


def main(argv=None):
    from mmsgen.core.errors import FileProblem, StatusError, UsageError, ViewError   # not the api: a fast start
    argv = sys.argv[1:] if argv is None else list(argv)
    if not argv and not os.environ.get("_MMSGEN_COMPLETE"):
        click.echo(cli.get_help(click.Context(cli, info_name="mmsgen")))
        return
    _note_old_spellings(argv)
    from mmsgen.core.text import terminal_text

    def say(line: str) -> None:               # one line, whatever the file or value it quotes
        click.echo(terminal_text(line), err=True)
    from mmsgen.core.errors import ModelWarning
    default_show = warnings.showwarning

    def show(message, category, *args, **kwargs):   # a model file's doubt: one located line, like its errors
        if issubclass(category, ModelWarning):
            say(f"mmsgen: warning: {message}")
        else:
            default_show(message, category, *args, **kwargs)
    warnings.showwarning = show
    try:
        cli.main(args=argv, prog_name="mmsgen", standalone_mode=False)
    except ModelError as exc:
        say(f"mmsgen: {exc}")
        sys.exit(2)
    except FileProblem as exc:
        say(f"mmsgen: error: {exc}")
        sys.exit(2)
    except (UsageError, ViewError, click.UsageError, click.BadParameter) as exc:
        if isinstance(exc, click.NoSuchOption) and exc.ctx is not None and exc.possibilities:
            exc.possibilities = current_spellings(exc.ctx.info_name, exc.possibilities)
        msg = exc.format_message() if isinstance(exc, click.ClickException) else str(exc)
        say(f"mmsgen: error: {' '.join(msg.split())}")
        sys.exit(2)
    except click.ClickException as exc:
        say(f"mmsgen: error: {' '.join(exc.format_message().split())}")
        sys.exit(2)
    except StatusError as exc:
        say(f"mmsgen: {exc}")
        sys.exit(3)
    except click.exceptions.Abort:
        sys.exit(1)
    except (BrokenPipeError, KeyboardInterrupt):
        sys.exit(1)
    except Exception as exc:  # an internal error: one line, the traceback on request
        if os.environ.get("MMSGEN_DEBUG"):
            raise
        click.echo(f"mmsgen: internal error: {type(exc).__name__}: {exc} (set MMSGEN_DEBUG=1 for the traceback)",
                   err=True)
        sys.exit(70)
    finally:                      # main called in a process that goes on (tests, an embedding tool)
        warnings.showwarning = default_show


if __name__ == "__main__":
    main()
