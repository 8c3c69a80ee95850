"""Output files named on the command line: checked before any work, errors as one sentence.

Library code (plots, sweeps) and the CLI share these, so a bad ``--out`` is refused the
same way whoever writes it; ``refuse_overwrite`` is the one guard that keeps an output
from replacing a file the same command reads.
"""

from __future__ import annotations

import contextlib
from collections.abc import Collection, Iterator, Mapping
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


def _same_file(a: Path, b: Path) -> bool:
    """Whether two paths name one file (a link or another spelling of it included)."""
    try:
        if a.exists() and b.exists():
            return a.samefile(b)
        return a.resolve() == b.resolve()
    except OSError:
        return False


def refuse_overwrite(
    outputs: Mapping[str, Path],
    inputs: Mapping[str, Path],
    folders: Mapping[str, tuple[Path, Collection[str]]],
) -> None:
    """Raise UserError if an output would replace a file the same command reads: one of
    ``inputs`` (by its name in the message), a file with one of the suffixes read from one
    of ``folders`` (a run directory's logs, a folder's configs) inside it, or another
    output. Outputs are named by their flag; all is checked before any work is done."""
    named = list(outputs.items())
    for i, (flag, out) in enumerate(named):
        for label, source in inputs.items():
            if _same_file(out, source):
                raise UserError(
                    f"{flag} {out} is {label}, which this command reads; name another file "
                    "so that it is not replaced"
                )
        for label, (folder, suffixes) in folders.items():
            inside = out.resolve().is_relative_to(folder.resolve())
            if inside and folder.is_dir() and out.suffix.lower() in suffixes:
                raise UserError(
                    f"{flag} {out} lies in {label} {folder} among the {'/'.join(suffixes)} "
                    "files this command reads; name a file elsewhere or of another kind"
                )
        for other, path in named[i + 1 :]:
            if _same_file(out, path):
                raise UserError(f"{flag} and {other} both name {out}; name two files")
