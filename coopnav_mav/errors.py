"""The one error type a user can cause: its message is a sentence, shown without traceback."""

from __future__ import annotations

from collections.abc import Callable
from typing import TypeVar


class UserError(Exception):
    """Bad input or an expected failure the user must act on; the CLI exits with status 2."""


_T = TypeVar("_T")


def parse_nested(parse: Callable[[str], _T], text: str, error: Callable[[str], Exception]) -> _T:
    """``parse(text)`` (a TOML or JSON reader); ``error(sentence)`` raised instead of the
    RecursionError of a file nesting its lists or tables deeper than the parser can follow:
    the one depth check every reader of a user's file goes through."""
    try:
        return parse(text)
    except RecursionError:
        raise error("nests its lists or tables too deeply to be read") from None
