"""Robot names and any text from an input file, for people and terminals.

One rule for robot names, the same in every reader (scenario YAML, plan JSON): a name is a
string of 1 to `MAX_NAME_LENGTH` characters, not blank, every character printable. Not
printable (Python's ``str.isprintable``, by Unicode category) are control characters (Cc:
a terminal would act on them), format characters (Cf: the bidi overrides U+202A..U+202E and
isolates U+2066..U+2069 reorder what a reader sees, zero-width joiners U+200B..U+200D hide
in a name that looks like another), surrogates (Cs: not text, cannot be written as UTF-8),
private-use and unassigned code points, and separators other than the ASCII space (line
and paragraph separators, no-break spaces). `name_problem` says what is wrong with a name.

Any string can still reach the terminal (a file name, a name in an old file): `terminal_text`
shows every character that is not printable as an escape (``\\x07``, ``\\u202e``), and
`markup_text` also escapes Rich's markup (``[/]`` would otherwise end a style, or crash).
`describe_token` describes a piece of a file in a message without echoing it, unless it is a
short number: a file that is not a map (``/etc/passwd``) is never shown.
"""

from __future__ import annotations

import re

#: Longest robot name, in characters.
MAX_NAME_LENGTH = 200


def _first_unprintable(text: str) -> tuple[int, str] | None:
    for k, ch in enumerate(text):
        if not ch.isprintable():
            return k, ch
    return None


def _category(ch: str) -> str:
    import unicodedata

    code = unicodedata.category(ch)
    return {
        "Cc": "the control character",
        "Cf": "the invisible format character",
        "Cs": "the surrogate",
        "Co": "the private-use character",
        "Cn": "the unassigned code point",
        "Zl": "the line separator",
        "Zp": "the paragraph separator",
        "Zs": "the non-ASCII space",
    }.get(code, "the unprintable character")


def name_problem(name) -> str | None:
    """What is wrong with ``name`` as a robot name (one phrase, e.g. ``holds the control
    character U+0007 at position 3``), or None when it follows the rule (module text)."""
    if not isinstance(name, str):
        return f"must be a string, got {type(name).__name__}"
    if not name:
        return "is empty"
    if len(name) > MAX_NAME_LENGTH:
        return f"has {len(name)} characters, more than the limit of {MAX_NAME_LENGTH}"
    if not name.strip():
        return "is blank"
    found = _first_unprintable(name)
    if found is not None:
        k, ch = found
        return f"holds {_category(ch)} U+{ord(ch):04X} at position {k + 1} (names are printable text)"
    return None


def _escape(ch: str) -> str:
    code = ord(ch)
    if code < 0x100:
        return f"\\x{code:02x}"
    if code < 0x10000:
        return f"\\u{code:04x}"
    return f"\\U{code:08x}"


def terminal_text(text, max_chars: int | None = 80) -> str:
    """``text`` (any object, shown by ``str``) safe to print on a terminal: every character
    that is not printable becomes an escape (``\\x1b``, ``\\u202e``, ``\\ud800``); with
    ``max_chars``, longer text is cut and ends in ``…``. Not for Rich markup: `markup_text`."""
    text = str(text)
    cut = max_chars is not None and len(text) > max_chars
    if cut:
        text = text[: max(1, max_chars - 1)]
    shown = "".join(ch if ch.isprintable() else _escape(ch) for ch in text)
    return shown + "…" if cut else shown


def markup_text(text, max_chars: int | None = 80) -> str:
    """`terminal_text` with Rich's markup escaped, for a Rich table cell, title or a
    ``print`` with markup: ``[/]`` shows as it is instead of ending a style, and Rich shows
    exactly the text. A trailing backslash is doubled (as Rich's own `escape` does), so that
    it cannot escape markup put after it; alone it then shows doubled. Where no markup is
    needed, `rich_text` is simpler."""
    shown = terminal_text(text, max_chars)
    out, done = [], 0
    for found in _BRACKET.finditer(shown):
        backslashes = found.group(1)
        # Rich halves the backslashes before a tag, and only drops the one of "\[" elsewhere.
        tag = _TAG.match(shown, found.end() - 1) is not None
        out += [shown[done : found.start()], backslashes * (2 if tag else 1), "\\["]
        done = found.end()
    out.append(shown[done:])
    escaped = "".join(out)
    trailing = len(escaped) - len(escaped.rstrip("\\"))
    return escaped + "\\" if trailing % 2 else escaped


def rich_text(text, max_chars: int | None = 80):
    """`terminal_text` as a Rich ``Text``: a table cell or title that Rich never reads as
    markup."""
    from rich.text import Text

    return Text(terminal_text(text, max_chars))


_BRACKET = re.compile(r"(\\*)\[")
#: What Rich reads as a tag (rich.markup's pattern).
_TAG = re.compile(r"\[[a-z#/@][^[]*?]")
_SHORT_NUMBER = re.compile(r"[+-]?[0-9]{1,6}(\.[0-9]{1,6})?")


def describe_token(token: str) -> str:
    """A piece of a file for a message, without its content: a short number is quoted (it
    helps and tells nothing), anything else is described by its length."""
    if not token:
        return "nothing"
    if _SHORT_NUMBER.fullmatch(token):
        return repr(token)
    n = len(token)
    return f"text of {n} character{'s' if n != 1 else ''}"
