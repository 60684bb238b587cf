"""The cache is trusted only after verification, and writes never surprise (docs/threat-model.md).

Every case runs the real CLI in a child process (a module that would crash or run injected code
takes only the child with it) on a cache of its own."""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
MODEL = ROOT / "models" / "chaplygin_sleigh.yaml"       # the smallest shipped model: quick to derive
PREFIX = "chaplygin_sleigh"
IS_ROOT = hasattr(os, "geteuid") and os.geteuid() == 0


def mmsgen(*argv, cache, cwd=None):
    env = {**os.environ, "MMSGEN_CACHE": str(cache), "MMSGEN_CFLAGS": "-O0"}
    return subprocess.run([sys.executable, "-m", "mmsgen.cli", *map(str, argv)], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=300)


def one_line_exit_2(proc, *needles):
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert proc.returncode == 2, (proc.returncode, proc.stderr)
    assert len(lines) == 1 and "Traceback" not in proc.stderr, proc.stderr
    for n in needles:
        assert n in lines[0], (n, lines[0])


def simulate(cache, cwd, name="run.csv"):
    return mmsgen("simulate", MODEL, "--duration", "0.05", "--dt", "0.01", "-q", "-o", name, cache=cache, cwd=cwd)


@pytest.fixture(scope="module")
def reference_c(tmp_path_factory):
    """The sleigh's C from a clean cache, to compare what a tampered cache gives with."""
    d = tmp_path_factory.mktemp("clean")
    proc = mmsgen("generate", MODEL, "-o", d / "out", "-q", cache=d / "cache")
    assert proc.returncode == 0, proc.stderr
    return {ext: (d / "out" / f"{PREFIX}.{ext}").read_bytes() for ext in ("c", "h")}


def generated_entry(cache) -> Path:
    entries = [p for p in (cache / "generated").iterdir() if not p.name.startswith(".")]
    assert len(entries) == 1, entries
    return entries[0]


CONSTRUCTOR = (b"\n#include <stdio.h>\n__attribute__((constructor)) static void injected(void)"
               b" { FILE *f = fopen(\"pwned\", \"w\"); if (f) fclose(f); }\n")


@pytest.mark.parametrize("damage", ["constructor", "truncated", "emptied"])
def test_a_damaged_cached_c_is_derived_again(tmp_path, reference_c, damage):
    cache = tmp_path / "cache"
    assert simulate(cache, tmp_path).returncode == 0
    c = generated_entry(cache) / f"{PREFIX}.c"
    data = c.read_bytes()
    c.write_bytes({"constructor": data + CONSTRUCTOR, "truncated": data[:len(data) // 2], "emptied": b""}[damage])
    shutil.rmtree(cache / "modules")                     # so that the next run compiles what it is given
    assert simulate(cache, tmp_path).returncode == 0
    assert not (tmp_path / "pwned").exists()
    proc = mmsgen("generate", MODEL, "-o", tmp_path / "out", "-q", cache=cache)
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "out" / f"{PREFIX}.c").read_bytes() == reference_c["c"]   # never copied out
    (tmp_path / "gen").mkdir()
    for ext in ("c", "h"):
        (tmp_path / "gen" / f"{PREFIX}.{ext}").write_bytes(reference_c[ext])
    c.write_bytes(data[:100])
    assert mmsgen("check", MODEL, tmp_path / "gen", cache=cache).returncode == 0


@pytest.mark.parametrize("damage", ["truncated", "emptied", "random", "other-module"])
def test_a_damaged_cached_module_is_rebuilt_never_loaded(tmp_path, damage):
    cache = tmp_path / "cache"
    assert simulate(cache, tmp_path).returncode == 0
    modules = [p for p in (cache / "modules").glob("*.so")]
    assert len(modules) == 1
    data = modules[0].read_bytes()
    damaged = {"truncated": data[:1000], "emptied": b"", "random": os.urandom(len(data)),
               "other-module": data + b"\0"}[damage]
    modules[0].write_bytes(damaged)
    for _ in range(2):                                   # the first run rebuilds, the second finds it sound
        proc = simulate(cache, tmp_path)
        assert proc.returncode == 0, proc.stderr
    import hashlib
    (module,) = (cache / "modules").glob("*.so")           # one module, sound: it hashes to its name
    assert module.name.endswith(f"-{hashlib.sha256(module.read_bytes()).hexdigest()}.so")
    assert module.read_bytes() != damaged


@pytest.mark.skipif(not IS_ROOT, reason="giving a directory to another user needs root")
def test_a_cache_owned_by_another_user_is_refused(tmp_path):
    cache = tmp_path / "cache"
    cache.mkdir(mode=0o700)
    os.chown(cache, 12345, 12345)
    one_line_exit_2(simulate(cache, tmp_path), "belongs to another user")
    assert list(cache.iterdir()) == []


@pytest.mark.parametrize("where", ["root", "modules"])
def test_a_cache_others_may_write_is_refused(tmp_path, where):
    cache = tmp_path / "cache"
    target = cache if where == "root" else cache / "modules"
    target.mkdir(parents=True)
    os.chmod(target, 0o777)
    proc = simulate(cache, tmp_path)
    one_line_exit_2(proc, "others may write to it")
    assert not (cache / "modules").exists() or list((cache / "modules").iterdir()) == []


def test_cache_directories_are_private(tmp_path):
    cache = tmp_path / "cache"
    assert simulate(cache, tmp_path).returncode == 0
    for d in [cache, *[p for p in cache.rglob("*") if p.is_dir()]]:
        assert d.stat().st_mode & 0o077 == 0, d


def test_four_concurrent_cold_runs(tmp_path):
    """Four runs at once on an empty cache, 4 rounds: every one succeeds and writes the same CSV.
    Each round is four cold derivations and compilations of the bicycle racing for the same cache
    entries (the 8 rounds this test once had were a minute of the suite)."""
    outputs = set()
    for r in range(4):
        cache = tmp_path / f"cache{r}"
        with ThreadPoolExecutor(4) as pool:
            procs = list(pool.map(lambda k: simulate(cache, tmp_path, f"r{r}_{k}.csv"), range(4)))
        for p in procs:
            assert p.returncode == 0, p.stderr
        outputs |= {(tmp_path / f"r{r}_{k}.csv").read_bytes() for k in range(4)}
        shutil.rmtree(cache)
    assert len(outputs) == 1


def test_the_output_does_not_depend_on_the_cache_history(tmp_path):
    """The same content under two file names: each header names its own file, whatever came first."""
    cache = tmp_path / "cache"
    for name in ("first.yaml", "second.yaml"):
        shutil.copy(MODEL, tmp_path / name)
    for name in ("first.yaml", "second.yaml"):
        proc = mmsgen("generate", tmp_path / name, "-o", tmp_path / name[:-5], "-q", cache=cache)
        assert proc.returncode == 0, proc.stderr
        assert f"from {name}" in (tmp_path / name[:-5] / f"{PREFIX}.h").read_text()
        assert mmsgen("check", tmp_path / name, tmp_path / name[:-5], cache=cache).returncode == 0


def test_a_link_in_the_output_directory_is_never_followed(tmp_path):
    cache, out, outside = tmp_path / "cache", tmp_path / "out", tmp_path / "precious.c"
    out.mkdir()
    outside.write_text("precious\n")
    (out / f"{PREFIX}.c").symlink_to(outside)
    one_line_exit_2(mmsgen("generate", MODEL, "-o", out, "-q", cache=cache), "symbolic link")
    assert outside.read_text() == "precious\n"
    assert not (out / f"{PREFIX}.h").exists()                      # nothing half written
    assert mmsgen("generate", MODEL, "-o", out, "-q", "--force", cache=cache).returncode == 0
    assert outside.read_text() == "precious\n"
    assert not (out / f"{PREFIX}.c").is_symlink()
    assert [p.name for p in out.iterdir() if p.name.endswith(".tmp")] == []


def test_a_file_mmsgen_did_not_write_is_kept(tmp_path):
    cache, out = tmp_path / "cache", tmp_path / "out"
    out.mkdir()
    (out / "stdio.h").write_text("/* mine */\n")
    one_line_exit_2(mmsgen("generate", MODEL, "--prefix", "stdio", "-o", out, "-q", cache=cache),
                    "stdio.h", "not written by mmsgen", "--force")
    assert (out / "stdio.h").read_text() == "/* mine */\n"
    assert not (out / "stdio.c").exists()
    assert mmsgen("generate", MODEL, "--prefix", "stdio", "-o", out, "-q", "--force", cache=cache).returncode == 0
    assert "mmsgen" in (out / "stdio.h").read_text()


def test_regenerating_replaces_only_what_mmsgen_wrote(tmp_path):
    cache, out = tmp_path / "cache", tmp_path / "out"
    for _ in range(2):                                     # its own files, again: replaced without --force
        assert mmsgen("generate", MODEL, "-o", out, "-q", cache=cache).returncode == 0
    c = out / f"{PREFIX}.c"
    c.write_text(c.read_text() + "/* a local edit */\n")
    one_line_exit_2(mmsgen("generate", MODEL, "-o", out, "-q", cache=cache), "changed since mmsgen wrote it")
    assert c.read_text().endswith("/* a local edit */\n")


@pytest.mark.parametrize("target", ["/dev/null", "/proc/self", "file", "readonly"])
def test_paths_that_cannot_be_written(tmp_path, target):
    cache = tmp_path / "cache"
    if target == "file":
        target = tmp_path / "a_file"
        target.write_text("x\n")
    elif target == "readonly":
        if IS_ROOT:
            pytest.skip("root writes into a read-only directory")
        target = tmp_path / "ro"
        target.mkdir()
        os.chmod(target, 0o555)
    proc = mmsgen("generate", MODEL, "-o", target, "-q", cache=cache)
    one_line_exit_2(proc, str(target))


def test_a_csv_path_that_is_a_link_replaces_the_link(tmp_path):
    cache, outside = tmp_path / "cache", tmp_path / "precious.csv"
    outside.write_text("precious\n")
    (tmp_path / "run.csv").symlink_to(outside)
    assert simulate(cache, tmp_path).returncode == 0
    assert outside.read_text() == "precious\n"
    assert not (tmp_path / "run.csv").is_symlink()


def test_a_csv_that_cannot_be_written(tmp_path):
    one_line_exit_2(simulate(tmp_path / "cache", tmp_path, "/proc/self/run.csv"), "/proc/self/run.csv")


@pytest.mark.parametrize("target", ["notes.csv", "notes.json"])
def test_simulate_keeps_a_file_it_did_not_write(tmp_path, target):
    """-o notes.csv over someone's notes (or over the .json beside it) is refused with one line, and
    the file kept; --force replaces it; a run's own CSV is replaced without asking."""
    cache = tmp_path / "cache"
    (tmp_path / target).write_text("my notes\n")
    run = ["simulate", MODEL, "--duration", "0.1", "--dt", "0.01", "-o", tmp_path / "notes.csv", "-q"]
    one_line_exit_2(mmsgen(*run, cache=cache), target, "not a run's")
    assert (tmp_path / target).read_text() == "my notes\n"
    assert mmsgen(*run, "--force", cache=cache).returncode == 0
    assert (tmp_path / "notes.csv").read_text().startswith("t,")
    assert mmsgen(*run, cache=cache).returncode == 0               # its own: replaced
