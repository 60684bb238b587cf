"""The manual: it builds in strict mode (no broken link, no page left out of the navigation), and
its examples run as written.

Runnable blocks, in README.md and every page of docs/, in the order they appear (one scratch
directory per file, where models/, scenarios/, examples/ and generated/ are the repository's):

- ```console: each `$ command` runs in bash and must exit 0; the lines shown after it must all
  appear in what it prints (a line `...` stands for lines not shown, `...` within a line for a
  time or path that differs from machine to machine). `make ...` lines are the
  set-up commands, run by CI itself, and are skipped.
- ```sh: the block runs as one bash script and must exit 0.
- ```c whose first line is `/* NAME.c ...`: written to NAME.c, for a later block to compile.
- ```python: run with the Python of this venv; a block of `>>>` lines runs as a doctest.

Other blocks (yaml, text, make, cmake, a c fragment) are illustrations and are not run.
"""
from __future__ import annotations

import doctest
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md"] + sorted((ROOT / "docs").glob("*.md"))
FENCE = re.compile(r"^```(\w*)[^\n]*\n(.*?)^```", re.S | re.M)
SHARED = ("models", "scenarios", "examples", "generated", "tests")


GENERATED_REGION = re.compile(r"<!-- mmsgen:([\w-]+) -->.*?<!-- /mmsgen:\1 -->", re.S)


def blocks(page: Path):
    """The page's fenced blocks, but for those of a generated reference region: the Python API's
    examples are its docstrings', which run as doctests (test_the_api_docstrings_run_as_doctests)."""
    text = GENERATED_REGION.sub("", page.read_text())
    return [(m[1], m[2]) for m in FENCE.finditer(text)]


def console_commands(text: str):
    """(command, expected output lines) of a console block."""
    out, lines = [], text.splitlines()
    i = 0
    while i < len(lines):
        line = lines[i]
        if not line.startswith("$ "):
            i += 1
            continue
        cmd = line[2:]
        while cmd.rstrip().endswith("\\") and i + 1 < len(lines):
            i += 1
            cmd = cmd.rstrip()[:-1] + " " + lines[i].strip()
        i += 1
        expected = []
        while i < len(lines) and not lines[i].startswith("$ "):
            if lines[i].strip() and lines[i].strip() != "...":
                expected.append(lines[i].strip())
            i += 1
        out.append((cmd, expected))
    return out


def shown(expected: str, printed: str) -> bool:
    """A printed line is the one the page shows, where `...` inside a line stands for any text (a
    time measured on the machine at hand)."""
    if "..." not in expected:
        return expected == printed
    return re.fullmatch(".*".join(map(re.escape, expected.split("..."))), printed) is not None


def scratch(tmp_path: Path) -> Path:
    work = tmp_path / "work"
    work.mkdir()
    for name in SHARED:
        (work / name).symlink_to(ROOT / name)
    return work


def bash(script: str, cwd: Path) -> subprocess.CompletedProcess:
    env = dict(os.environ, PATH=f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}",
               PYTHONPATH=str(ROOT))
    return subprocess.run(["bash", "-e", "-o", "pipefail", "-c", script], cwd=cwd, env=env, capture_output=True,
                          text=True, timeout=600)


@pytest.mark.slow
def test_the_manual_builds_in_strict_mode(tmp_path):
    pytest.importorskip("mkdocs")
    res = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "-q", "-d", str(tmp_path / "site")],
                         cwd=ROOT, capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    cli_page = (tmp_path / "site" / "cli.html").read_text()
    assert "mmsgen simulate" in cli_page and "--duration" in cli_page          # generated, not written
    api_page = (tmp_path / "site" / "python-api.html").read_text()
    assert "initial_state" in api_page and "CompiledModel" in api_page
    # issue 36, item 16: read offline from file://, as a checkout's reader opens it
    for page in sorted((tmp_path / "site").glob("*.html")):
        html = page.read_text()
        fetched = re.findall(r'<(?:script|link)\b[^>]*\b(?:src|href)="(https?:)?//', html)
        assert not fetched, (page.name, "a script or style from the network")
        assert not re.search(r'\b(?:href|src)="/(?!/)', html), (page.name, "a root-absolute link")
    # a docstring's <prefix> is shown, not taken for a tag; a paragraph after a list is no bullet
    text = re.sub(r"<code>.*?</code>", "", api_page, flags=re.S)
    assert "<prefix>" not in text
    returns = api_page[api_page.index('<h3 id="compiledmodelinitial_state'):]
    returns = returns[returns.index("<strong>Returns</strong>"):returns.index("<strong>Examples</strong>")]
    assert returns.count("<li>") == 1, returns
    # every page is in the navigation (strict mode refuses a link to a page that is not)
    nav = (ROOT / "mkdocs.yml").read_text()
    for page in sorted((ROOT / "docs").glob("*.md")):
        assert page.name in nav, page.name


def test_every_page_has_runnable_examples_or_none_that_look_runnable():
    """A shell command written as a plain block would escape the runner: refused."""
    for page in PAGES:
        for lang, text in blocks(page):
            if lang == "":
                assert not re.search(r"^\$ |^mmsgen ", text, re.M), (page.name, text[:80])


def runnable(page: Path) -> list:
    return [(lang, text) for lang, text in blocks(page) if lang in ("console", "sh", "python")
            or (lang == "c" and re.match(r"/\* \w+\.c", text))]


@pytest.mark.slow
@pytest.mark.parametrize("page", [p for p in PAGES if runnable(p)], ids=lambda p: p.name)
def test_the_examples_run_as_written(page, tmp_path):
    work = scratch(tmp_path)
    for lang, text in runnable(page):
        if lang == "c":
            name = re.match(r"/\* (\w+\.c)", text)[1]
            (work / name).write_text(text)
        elif lang == "sh":
            res = bash(text, work)
            assert res.returncode == 0, f"{page.name}:\n{text}\n{res.stdout}{res.stderr}"
        elif lang == "console":
            for cmd, expected in console_commands(text):
                if cmd.lstrip().startswith("make "):
                    continue
                res = bash(cmd, work)
                printed = [line.strip() for line in (res.stdout + res.stderr).splitlines()]
                assert res.returncode == 0, f"{page.name}: $ {cmd}\n{res.stdout}{res.stderr}"
                for line in expected:
                    assert any(shown(line, got) for got in printed), \
                        f"{page.name}: $ {cmd}\nexpected: {line}\ngot:\n{res.stdout}{res.stderr}"
        elif text.lstrip().startswith(">>>"):
            old = Path.cwd()
            os.chdir(work)
            try:
                parser = doctest.DocTestParser()
                test = parser.get_doctest(text, {}, page.name, str(page), 0)
                runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS)
                runner.run(test)
                assert runner.failures == 0, f"{page.name}: a doctest failed"
            finally:
                os.chdir(old)
        else:
            res = subprocess.run([sys.executable, "-c", text], cwd=work, capture_output=True, text=True, timeout=600,
                                 env=dict(os.environ, PYTHONPATH=str(ROOT)))
            assert res.returncode == 0, f"{page.name}:\n{text}\n{res.stdout}{res.stderr}"


def test_the_api_docstrings_run_as_doctests(monkeypatch):
    """The Python API's examples, wherever its layers write them, run with the API's names at hand."""
    from mmsgen import api
    from mmsgen.codegen import generate
    from mmsgen.runtime import compiled, initial, integrate, run, tables
    monkeypatch.chdir(ROOT)
    total = 0
    for module in (api, generate, compiled, initial, integrate, run, tables):
        failures, tried = doctest.testmod(module, optionflags=doctest.ELLIPSIS, extraglobs=vars(api))
        assert failures == 0, module.__name__
        total += tried
    assert total >= 10


def test_the_committed_reference_pages_are_current():
    """docs/cli.md and docs/python-api.md hold the generated reference, committed so that a reader of
    the repository sees the real pages: it is what the code gives now (`make reference` rewrites it),
    as generated/ is what `mmsgen generate` emits (issue 34, item 5)."""
    from tools import manual
    assert manual.stale_pages(ROOT / "docs") == []
    for which, name in manual.REFERENCE_PAGES.items():
        text = (ROOT / "docs" / name).read_text()
        assert text.count(f"<!-- mmsgen:{which} -->") == 1 and text.count(f"<!-- /mmsgen:{which} -->") == 1
    cli_page = (ROOT / "docs" / "cli.md").read_text()
    assert "## mmsgen simulate" in cli_page and "--tls-ca-file" in cli_page
    assert "## `generate(" in (ROOT / "docs" / "python-api.md").read_text()


def test_no_build_artefact_is_committed():
    """cppcheck's by-products (.ctu-info, .dump) and compiled objects are ignored, never committed."""
    listed = subprocess.run(["git", "ls-files"], capture_output=True, text=True, cwd=ROOT)
    if listed.returncode != 0:
        pytest.skip("not a git checkout")
    artefacts = [f for f in listed.stdout.splitlines()
                 if f.endswith((".ctu-info", ".dump", ".o", ".so", ".pyc", ".analyzerinfo"))]
    assert artefacts == []
