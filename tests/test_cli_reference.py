"""The command line as a reference: every option documented, one vocabulary across commands (the
old spellings still parse, with a note), and the table of exit codes in `mmsgen --help` matching
what the commands do."""
from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import click
import pytest

from mmsgen import __version__, cli

ROOT = Path(__file__).resolve().parents[1]
MODELS = ROOT / "models"
DISC = MODELS / "rolling_disc.yaml"


def mmsgen(*args, env=None):
    res = subprocess.run([sys.executable, "-m", "mmsgen.cli", *map(str, args)], capture_output=True, text=True,
                         cwd=ROOT, env={**os.environ, **(env or {})})
    return res.returncode, res.stdout, res.stderr


def test_every_command_and_option_has_help():
    for name, command in cli.cli.commands.items():
        assert command.help and len(command.help) > 20, name
        for param in command.params:
            if isinstance(param, click.Option) and not param.hidden:
                assert param.help and len(param.help) > 10, f"{name} {param.opts}"


def test_one_vocabulary():
    """The same idea has the same spelling in every command that takes it."""
    spelled = {}
    for name, command in cli.cli.commands.items():
        for param in command.params:
            if isinstance(param, click.Option):
                shown = [o for o in param.opts if o not in cli.OLD_SPELLINGS.get(name, {})]
                spelled.setdefault(param.name, set()).add(tuple(sorted(shown)))
    for dest in ("params", "quiet", "speeds", "fixed", "initial", "out", "out_dir", "out_path"):
        assert len(spelled.get(dest, {()})) == 1 or dest in ("fixed", "initial"), (dest, spelled.get(dest))
    # initial values are -i/--initial wherever they are given one by one
    assert ("--initial", "-i") in spelled["initial"] and ("--initial", "-i") in spelled["fixed"]
    assert spelled["params"] == {("--param", "-p")}
    assert spelled["quiet"] == {("--quiet", "-q")}
    assert spelled["speeds"] == {("--speed",)}
    help_text = "".join(cmd.get_help(click.Context(cmd, info_name=n)) for n, cmd in cli.cli.commands.items())
    for old in {o for table in cli.OLD_SPELLINGS.values() for o in table}:
        assert not re.search(rf"{re.escape(old)}\b(?!-)", help_text), old      # hidden from --help


def test_old_spellings_still_work_with_a_note(tmp_path):
    code, out, err = mmsgen("eig", DISC, "--speeds", "1:2:1", "-q")
    assert code == 0 and "summary:" in out, err
    assert err.strip() == "mmsgen: note: eig --speeds is now --speed (the old spelling goes in the next release)"
    code, _, err = mmsgen("simulate", DISC, "--t-end", "0.02", "--dt", "0.01", "-o", tmp_path / "a.csv", "-q")
    assert code == 0 and "--t-end is now --duration" in err
    code, _, err = mmsgen("simulate", DISC, "--duration", "0.02", "--dt", "0.01", "-o", tmp_path / "b.csv", "-q")
    assert code == 0 and err == ""
    assert (tmp_path / "a.csv").read_text() == (tmp_path / "b.csv").read_text()


def exit_table(help_text: str) -> dict:
    block = help_text.split("Exit status:")[1].split("Shell completion")[0]
    return {int(m[1]): m[2] for m in re.finditer(r"^\s+(\d+)\s+(\S.*)$", block, re.M)}


def test_the_exit_code_table_is_what_the_commands_do(tmp_path, monkeypatch):
    code, out, _ = mmsgen("--help")
    assert code == 0
    table = exit_table(out)
    assert sorted(table) == [code for code, _ in cli.EXIT_CODES] == [0, 1, 2, 3, 70]
    # 0: success
    assert mmsgen("info", DISC)[0] == 0
    # 1: check finds a difference
    shutil.copytree(ROOT / "generated" / "rolling_disc", tmp_path / "g")
    c = tmp_path / "g" / "rolling_disc.c"
    c.write_text(c.read_text().replace("Implements", "Implemented", 1))
    code, out, err = mmsgen("check", DISC, tmp_path / "g")
    assert code == 1 and out.startswith("---") and "is stale" in err
    # 2: bad input, one line each: a model file's error, a directory that does not exist, the wrong
    # kind of file
    bad = tmp_path / "bad.yaml"
    bad.write_text(DISC.read_text().replace("mass: m", "mass: -m", 1))
    for args in (["info", bad], ["check", DISC, tmp_path / "nonexistent"], ["run", DISC, "-o", tmp_path / "r"],
                 ["simulate", ROOT / "scenarios" / "turn.yaml", "--duration", "1", "--dt", "0.1", "-o", tmp_path / "s.csv"]):
        code, out, err = mmsgen(*args)
        assert code == 2 and len(err.strip().splitlines()) == 1 and "Traceback" not in err, (args, err)
    assert "this is a model file, not a scenario" in mmsgen("run", DISC, "-o", tmp_path / "r")[2]
    assert "this is a scenario file, not a model file" in mmsgen(
        "info", ROOT / "scenarios" / "turn.yaml")[2]
    # 3: a numerical failure (a disc lying flat: its contact point is undefined)
    code, _, err = mmsgen("simulate", DISC, "-i", "roll=1.5707963267948966", "--duration", "0.1", "--dt", "0.01",
                          "-o", tmp_path / "flat.csv", "-q")
    assert code == 3 and "lies flat" in err and len(err.strip().splitlines()) == 1, err
    # 70: an internal error (provoked here in-process), one line without a traceback
    def broken(*_a, **_k):
        raise RuntimeError("provoked")
    monkeypatch.setattr("mmsgen.api.load", broken)
    monkeypatch.delenv("MMSGEN_DEBUG", raising=False)
    with pytest.raises(SystemExit) as exc:
        cli.main(["info", str(DISC)])
    assert exc.value.code == 70


def test_version_and_completion():
    code, out, _ = mmsgen("--version")
    assert code == 0 and out.strip() == f"mmsgen, version {__version__}"
    code, out, _ = mmsgen(env={"_MMSGEN_COMPLETE": "bash_source"})
    assert code == 0 and "_mmsgen_completion()" in out and "complete " in out


def test_a_joint_named_like_an_attitude_angle_is_refused(tmp_path):
    """yaw, roll and pitch are the reference body's initial values and outputs in every model."""
    src = (MODELS / "two_wheeled_robot.yaml").read_text()
    bad = tmp_path / "robot.yaml"
    bad.write_text(src.replace("coordinate: rL", "coordinate: roll", 1))
    code, _, err = mmsgen("info", bad)
    assert code == 2 and "'roll' is a name of the state's layout or of the reference body's pose" in err, err
    assert "robot.yaml:" in err and "bodies[1].joint.coordinate" in err


def test_one_speed_gets_a_summary_in_its_own_terms():
    """eig at a single speed: no degenerate range '2 < v < 2', one summary at that speed."""
    code, out, _ = mmsgen("eig", MODELS / "bicycle_benchmark.yaml", "--speed", "5", "-q")
    assert code == 0 and out.strip().splitlines()[-1] == "summary: stable at V0y = 5"
    assert " < V0y < " not in out
    code, out, _ = mmsgen("eig", MODELS / "bicycle_benchmark.yaml", "--speed", "2", "-q")
    assert code == 0 and out.strip().splitlines()[-1] == "summary: unstable at V0y = 2 (no stable range)"
