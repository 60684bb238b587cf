"""The manual's reference pages, generated from the code so that they cannot drift from it: the
command line from the click commands (options, defaults, help, the exit codes), and the Python API
from the docstrings of :mod:`mmsgen.api`.

The generated text is committed in ``docs/cli.md`` and ``docs/python-api.md``, between the markers
``<!-- mmsgen:cli -->`` and ``<!-- /mmsgen:cli -->`` (likewise ``python-api``), so that a reader
of the repository sees it; ``python -m tools.manual write`` (``make reference``, and ``make docs``
before it builds) rewrites it, and ``tests/test_docs.py`` fails when it is not current, as
``make check-generated`` does for ``generated/``. MkDocs runs :func:`on_page_markdown` as a hook
(``mkdocs.yml``): it fills the same regions afresh and puts the README (the manual's first page)
in place of ``<!-- mmsgen:readme -->``. ``python -m tools.manual cli|python-api`` prints either
reference.
"""
from __future__ import annotations

import inspect
import re
import sys

import click

README_MARKER = "<!-- mmsgen:readme -->"
REFERENCE_PAGES = {"cli": "cli.md", "python-api": "python-api.md"}     # region name -> page in docs/


def filled(markdown: str, which: str, text: str) -> str:
    """``markdown`` with the region ``which`` (between ``<!-- mmsgen:WHICH -->`` and
    ``<!-- /mmsgen:WHICH -->``, or after a lone opening marker) holding ``text``."""
    begin, end = f"<!-- mmsgen:{which} -->", f"<!-- /mmsgen:{which} -->"
    if begin not in markdown:
        return markdown
    head, rest = markdown.split(begin, 1)
    tail = rest.split(end, 1)[1] if end in rest else "\n"
    return f"{head}{begin}\n\n{text.strip()}\n\n{end}{tail}"


def reference(which: str) -> str:
    return {"cli": cli_reference, "python-api": python_reference}[which]()


def stale_pages(docs_dir) -> list:
    """The committed reference pages whose generated region is not what the code gives now."""
    from pathlib import Path
    out = []
    for which, name in REFERENCE_PAGES.items():
        page = Path(docs_dir) / name
        text = page.read_text()
        if filled(text, which, reference(which)) != text:
            out.append(page)
    return out


def write_pages(docs_dir) -> list:
    """Rewrite the generated region of every reference page that is not current; the pages written."""
    from pathlib import Path
    written = []
    for which, name in REFERENCE_PAGES.items():
        page = Path(docs_dir) / name
        text = page.read_text()
        new = filled(text, which, reference(which))
        if new != text:
            page.write_text(new)
            written.append(page)
    return written


def readme_page() -> str:
    """The repository's README as the manual's first page: its links into docs/ made relative to
    docs/, its other links to files of the repository left as text."""
    from pathlib import Path
    text = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    text = re.sub(r"\]\(docs/", "](", text)
    return re.sub(r"^# mmsgen\n", "# mmsgen\n", text, count=1)


def _cell(text: str) -> str:
    return " ".join(str(text).split()).replace("|", "\\|")


def _option_row(param: click.Option, old: dict) -> str:
    names = ", ".join(f"`{o}`" for o in param.opts + param.secondary_opts if o not in old)
    if param.is_flag:
        value = ""
    else:
        value = f"`{_cell(param.metavar or param.type.name.upper())}`" if not isinstance(param.type, click.Choice) \
            else " \\| ".join(f"`{c}`" for c in param.type.choices)
    notes = []
    if param.required:
        notes.append("required")
    if param.multiple:
        notes.append("repeatable")
    if param.show_default and param.default is not None and not param.is_flag:
        notes.append(f"default `{param.default}`")
    renamed = [o for o in param.opts if o in old]
    if renamed:
        notes.append("formerly " + ", ".join(f"`{o}`" for o in renamed))
    return f"| {names} | {value} | {_cell(param.help or '')} | {'; '.join(notes)} |"


def cli_reference() -> str:
    """The command line's reference in Markdown: every command, its arguments and options."""
    from mmsgen import cli
    out = ["## Exit status", "", "| status | meaning |", "|---|---|"]
    out += [f"| {code} | {_cell(text)} |" for code, text in cli.EXIT_CODES]
    out += ["", "Every command prints errors as one line on stderr (`mmsgen: error: ...`, or "
            "`mmsgen: FILE:LINE:COLUMN: FIELD: message` for a model or scenario file).", ""]
    for name in sorted(cli.cli.commands):
        command = cli.cli.commands[name]
        ctx = click.Context(command, info_name=name, parent=click.Context(cli.cli, info_name="mmsgen"))
        usage = " ".join(command.collect_usage_pieces(ctx))
        out += [f"## mmsgen {name}", "", f"```text\nmmsgen {name} {usage}\n```", "",
                inspect.cleandoc(command.help or ""), ""]
        old = cli.OLD_SPELLINGS.get(name, {})
        rows = [_option_row(p, old) for p in command.params if isinstance(p, click.Option) and not p.hidden]
        if rows:
            out += ["| option | value | meaning | notes |", "|---|---|---|---|", *rows,
                    "| `-h`, `--help` | | Show the command's help and exit. | |", ""]
    return "\n".join(out) + "\n"


_SECTION = re.compile(r"^(\w[\w ]*)\n-{3,}$", re.M)
_RST_ROLE = re.compile(r":\w+:`~?([^`]+)`")


def _rst_to_markdown(text: str) -> str:
    """``literal`` and :role:`target` as Markdown code."""
    return _RST_ROLE.sub(r"`\1`", text.replace("``", "`"))


def docstring_markdown(doc: str) -> str:
    """A numpy-style docstring as Markdown: sections as bold headings, parameters as a list, the
    examples as a Python block."""
    doc = inspect.cleandoc(doc or "")
    parts = _SECTION.split(doc)
    parts = [parts[0]] + [t if i % 2 == 0 else _rst_to_markdown(t) for i, t in enumerate(parts[1:])]
    parts[0] = _rst_to_markdown(parts[0])
    out = [_html_text(parts[0].strip())]
    for title, body in zip(parts[1::2], parts[2::2]):
        body = body.strip("\n")
        out.append(f"**{title}**")
        if title == "Examples":
            out.append("```python\n" + inspect.cleandoc(body) + "\n```")
            continue
        if title in ("Parameters", "Returns", "Raises", "Yields", "Attributes"):
            items, current, after, blank = [], None, [], False
            for line in body.splitlines():
                if after or (blank and _is_prose(line)):   # a paragraph after the list: text, not items
                    after.append(line)
                elif line and not line.startswith(" "):
                    name, _, kind = line.partition(" : ")
                    current = [f"- `{name.strip()}`" + (f" ({_html_text(kind.strip())})" if kind else "") + ":"]
                    items.append(current)
                elif current is not None and line.strip():
                    current.append(_html_text(line.strip()))
                blank = not line.strip()
            out.append("\n".join(" ".join(item) for item in items))
            if after:
                out.append(_html_text(inspect.cleandoc("\n".join(after))))
            continue
        out.append(_html_text(inspect.cleandoc(body)))
    return "\n\n".join(p for p in out if p)


def _is_prose(line: str) -> bool:
    """An unindented line that is a sentence, not a ``name : type`` entry (nor a bare type)."""
    return bool(line) and not line.startswith(" ") and " : " not in line and len(line.split()) > 3


_CODE_SPAN = re.compile(r"(`[^`]*`)")


def _html_text(text: str) -> str:
    """Markdown text whose ``<`` outside code spans is a character, not the start of an HTML tag:
    the browser hid every ``<prefix>`` of a docstring as an unknown tag."""
    return "".join(part if part.startswith("`") else part.replace("<", "&lt;")
                   for part in _CODE_SPAN.split(text))


def _signature(obj) -> str:
    try:
        sig = str(inspect.signature(obj))
    except (TypeError, ValueError):
        return "()"
    return sig.replace("(self, ", "(").replace("(self)", "()")


def python_reference() -> str:
    """The Python API's reference in Markdown, from the docstrings of mmsgen.api."""
    from mmsgen import api
    out = [docstring_markdown(api.__doc__), ""]
    for name in api.__all__:
        obj = getattr(api, name)
        kind = "class" if inspect.isclass(obj) else "function"
        out += [f"## `{name}{_signature(obj) if kind == 'function' else ''}`", "",
                docstring_markdown(obj.__doc__ or ""), ""]
        if kind == "class":
            for attr, member in sorted(vars(obj).items()):
                if attr.startswith("_"):
                    continue
                target = member.fget if isinstance(member, property) else member
                if not callable(target) and not isinstance(member, property):
                    continue
                head = f"{name}.{attr}" + ("" if isinstance(member, property) else _signature(target))
                out += [f"### `{head}`", "", docstring_markdown(getattr(target, "__doc__", "") or ""), ""]
    return "\n".join(out) + "\n"


def on_page_markdown(markdown: str, page=None, config=None, files=None) -> str:
    """MkDocs hook: each reference region filled afresh, the README in place of its marker."""
    for which in REFERENCE_PAGES:
        if f"<!-- mmsgen:{which} -->" in markdown:
            markdown = filled(markdown, which, reference(which))
    if README_MARKER in markdown:
        markdown = markdown.replace(README_MARKER, readme_page())
    return markdown


def on_post_template(output: str, template_name: str, config=None) -> str:
    """MkDocs hook: the 404 page's links relative to the site's root, where it lies. MkDocs writes
    them root-absolute (``/css/...``, ``/index.html``), which a server resolves but ``file://`` sends to
    the file system's root, so the page opened from a checkout had no style and dead links."""
    if template_name != "404.html":
        return output
    return re.sub(r'\b(href|src)="/(?!/)', r'\1="./', output)


def main(argv) -> int:
    """``write``: rewrite the committed reference pages; ``check``: exit 1 naming the stale ones;
    ``cli`` or ``python-api``: print that reference."""
    from pathlib import Path
    docs = Path(__file__).resolve().parents[1] / "docs"
    which = argv[0] if argv else "cli"
    if which == "write":
        for page in write_pages(docs):
            print(f"wrote {page}")
        return 0
    if which == "check":
        stale = stale_pages(docs)
        for page in stale:
            print(f"{page}: not current (make reference rewrites it)", file=sys.stderr)
        return 1 if stale else 0
    sys.stdout.write(reference(which))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
