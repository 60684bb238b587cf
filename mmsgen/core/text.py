"""User text in generated files: the one escaping point of each output language.

Descriptions, units, file names and the like are the model file's author's, and the model file is
untrusted input (docs/threat-model.md). Each output language has one function here through which
such text reaches it, and no other way in:

- :func:`c_comment`: text inside a C comment (``<prefix>.h`` and ``<prefix>.c``, the FMU's C);
- :func:`c_string`: the contents of a C string literal;
- :func:`c_macro_name`: a name made part of a C identifier (a macro ``<PREFIX>_X_<NAME>``);
- :func:`xml_text`: an attribute or text of FMI's ``modelDescription.xml`` (ElementTree escapes
  the markup; this removes what XML 1.0 cannot hold at all);
- :func:`script_json`: data inside an HTML ``<script>`` element (the view; Jinja2's autoescape
  is the HTML text's point);
- :func:`yaml_comment`: a ``#`` comment of a YAML file mmsgen writes (``import-urdf``'s header;
  the data itself is written by PyYAML's safe emitter);
- :func:`py_string`: a Python string literal, quotes included (the CasADi export's module);
- :func:`py_comment`: the rest of a ``#`` comment line of a Python file mmsgen writes;
- :func:`terminal_text`: a line the command line prints (``mmsgen info``, an error message): no
  escape sequence reaches the user's terminal.

Each is total (any str in, never an exception for text) and leaves ordinary text as it was, so a
plain description is printed as written and the shipped models' C is unchanged by them.
"""
from __future__ import annotations

import json
import re
import unicodedata

# The characters after ``??`` that make a trigraph (C99 5.2.1.1); -std=c99 replaces them in every
# part of the file, comments included, and ``??/`` is a backslash: a line splice.
_TRIGRAPH_LAST = set("=(/)'<!>-")


def _printable(text: str) -> str:
    """``text`` in printable ASCII on one line: white space and control characters (NUL, newlines,
    tabs, form feeds) become single spaces; a character beyond ASCII becomes ``<U+XXXX>``."""
    out = []
    for ch in str(text):
        code = ord(ch)
        if code < 0x20 or code == 0x7F or ch.isspace():
            out.append(" ")
        elif code > 0x7E:
            out.append(f"<U+{code:04X}>")
        else:
            out.append(ch)
    return re.sub(r" {2,}", " ", "".join(out)).strip()


def _no_trigraph(text: str) -> str:
    """A space between ``??`` and a trigraph's third character: no trigraph is ever formed."""
    out: list[str] = []
    for ch in text:
        if ch in _TRIGRAPH_LAST and len(out) >= 2 and out[-1] == "?" and out[-2] == "?":
            out.append(" ")
        out.append(ch)
    return "".join(out)


def c_comment(text: str) -> str:
    """``text`` as it may stand inside a C block comment without ending it, nesting one, splicing
    lines or changing anything outside it: printable ASCII on one line (:func:`_printable`), with
    ``*/`` and ``/*`` broken by a space (``* /``, ``/ *``), no trigraph, and a backslash kept only
    where a visible character follows it (one before a space or at the end would splice the next
    line into this one). Idempotent, and the identity on ordinary text."""
    s = _no_trigraph(_printable(text))
    s = re.sub(r"\\(?=\s|$)", "", s)          # a backslash never stands before a line's end
    while "*/" in s or "/*" in s:
        s = s.replace("*/", "* /").replace("/*", "/ *")
    s = re.sub(r" {2,}", " ", s).strip()
    if s.endswith("*"):                       # the template's own "/" after it cannot close it early
        s += " "
    if s.startswith("/"):                     # nor a "*" before it open another
        s = " " + s
    return s


def c_string(text: str) -> str:
    """``text`` as the contents of a C string literal (between its quotes): printable ASCII as it is
    but for ``\\``, ``"`` and ``?`` (escaped: no trigraph), every other byte of its UTF-8 as a
    three-digit octal escape (a hexadecimal one would swallow the digits after it)."""
    out = []
    for byte in str(text).encode("utf-8"):
        ch = chr(byte)
        if ch in '\\"?':
            out.append("\\" + ch)
        elif 0x20 <= byte <= 0x7E:
            out.append(ch)
        else:
            out.append(f"\\{byte:03o}")
    return "".join(out)


def c_macro_name(name: str) -> str:
    """``name`` as the upper-case tail of a C macro (``<PREFIX>_X_<NAME>``): every character that
    is not an ASCII letter or digit becomes ``_``. The loader admits only identifiers as names,
    so this changes no more than case; two names that it maps to one macro are refused where the
    macros are made (emit.index_macros)."""
    return re.sub(r"[^A-Za-z0-9]", "_", str(name)).upper()


def is_c_identifier(name: str) -> bool:
    """Whether ``name`` may stand in C as an identifier of its own (a prefix, a function's name)."""
    return re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", str(name)) is not None


# XML 1.0's Char production (section 2.2): what a document may hold at all, escaped or not
_XML_FORBIDDEN = re.compile("[^\t\n\r\x20-\ud7ff\ue000-\ufffd\U00010000-\U0010ffff]")


def xml_text(text: str) -> str:
    """``text`` as an XML attribute value or element text, before ElementTree escapes ``& < > "``:
    each character XML 1.0 cannot hold (NUL and the other control characters, lone surrogates,
    U+FFFE and U+FFFF) becomes U+FFFD, the replacement character, so the document stays
    well-formed and a host's parser reads it."""
    return _XML_FORBIDDEN.sub("\ufffd", str(text))


def script_json(data) -> str:
    """``data`` as JSON that may stand inside an HTML ``<script>`` element: deterministic, and with
    every ``<`` written ``\\u003c`` so that nothing in it can close the element (``</script>``) or
    open a comment (``<!--``)."""
    text = json.dumps(data, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return text.replace("<", "\\u003c")


def yaml_comment(text: str) -> str:
    """``text`` as the rest of a YAML ``#`` comment line: printable ASCII on one line, so that no line
    break (``\\n``, ``\\r``, NEL, U+2028, U+2029) ends the comment and starts data."""
    return _printable(text)


def py_string(text: str) -> str:
    """``text`` as a Python string literal, its quotes included: JSON's ASCII form, which Python
    reads back as the same string (every quote, backslash, line break and non-ASCII character an
    escape), so nothing in it can end the literal or start code."""
    return json.dumps(str(text), ensure_ascii=True)


def py_comment(text: str) -> str:
    """``text`` as the rest of a Python ``#`` comment line: printable ASCII on one line, so that no
    line break (``\\n``, ``\\r``, form feed, U+2028) ends the comment and starts code."""
    return _printable(text)


def terminal_text(text: str) -> str:
    """``text`` as a line may be printed to a terminal: each control or format character (ESC,
    which starts the sequences that recolour, retitle or rewrite a terminal, a newline that would
    fake a line of output, NUL, U+202E that reverses the text after it) written as its Python
    escape (``\\x1b``, ``\\n``, ``\\u202e``); printable text, non-ASCII included, as it is."""
    out = []
    for ch in str(text):
        if unicodedata.category(ch) in ("Cc", "Cf", "Cs", "Co", "Cn"):
            out.append(ch.encode("unicode_escape").decode("ascii"))
        else:
            out.append(ch)
    return "".join(out)
