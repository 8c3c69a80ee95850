"""Output files named on the command line: checked before any work, errors as one sentence.

Library code (plots, sweeps) and the CLI share these, so a bad ``--out`` is refused the
same way whoever writes it.
"""

from __future__ import annotations

import contextlib
from collections.abc import Collection, Iterator
from pathlib import Path

from coopnav_mav.errors import UserError


def output_file(path: str | Path, flag: str, suffixes: Collection[str] | None = None) -> Path:
    """An output file named with ``flag``, checked before any work is done: not a folder,
    a suffix among ``suffixes`` (lower case, without the dot) when given, its folder
    created if missing, and writable (probed by opening it for appending)."""
    path = Path(path)
    if path.is_dir():
        raise UserError(f"{flag} {path} is a folder; name a file")
    suffix = path.suffix.lower().lstrip(".")
    if suffixes is not None and suffix not in suffixes:
        named = f"suffix .{suffix}" if suffix else "no suffix"
        raise UserError(
            f"{flag} {path} has {named}; use one of " + ", ".join(f".{s}" for s in sorted(suffixes))
        )
    with writing(path, flag):
        path.parent.mkdir(parents=True, exist_ok=True)
        existed = path.exists()
        with path.open("ab"):
            pass
        if not existed:
            path.unlink()
    return path


@contextlib.contextmanager
def writing(path: Path, flag: str = "") -> Iterator[None]:
    """Turn an OSError while writing ``path`` (named with ``flag``) into one sentence."""
    try:
        yield
    except OSError as exc:
        named = f"{flag} {path}" if flag else str(path)
        raise UserError(f"{named} cannot be written ({exc.strerror or exc})") from None
