"""Logging for ``coopnav``: records to stderr at the level ``-v`` / ``-q`` ask for, the
project's own only (a library's records show with ``-vv``)."""

from __future__ import annotations

import logging
import sys

OWN_LOGGERS = ("coopnav_mav", "mock_vehicles")
"""Loggers of this project; every other logger's records show only with ``-vv``."""


class _Stderr(logging.Handler):
    """Writes records to the ``sys.stderr`` of the moment (tests swap it per test), as
    ``coopnav: warning: ...`` (the form of ``coopnav: error: ...``)."""

    def emit(self, record: logging.LogRecord) -> None:
        try:
            sys.stderr.write(f"coopnav: {record.levelname.lower()}: {self.format(record)}\n")
            sys.stderr.flush()
        except Exception:  # logging must never raise into the caller
            self.handleError(record)


_HANDLER = _Stderr()


def setup_logging(verbose: int = 0, quiet: bool = False) -> None:
    """Log to stderr: warnings and errors of this project (``-q``: errors only, ``-v``: and
    what it does, ``-vv``: debug detail, and every library's records); idempotent."""
    level = (
        logging.ERROR if quiet else (logging.WARNING, logging.INFO, logging.DEBUG)[min(verbose, 2)]
    )
    everyone = level == logging.DEBUG
    root = logging.getLogger()
    if _HANDLER not in root.handlers:
        root.addHandler(_HANDLER)
    root.setLevel(logging.DEBUG if everyone else logging.WARNING)
    _HANDLER.setLevel(level)
    if everyone:
        _HANDLER.removeFilter(_own_records)
    else:
        _HANDLER.addFilter(_own_records)
    for name in OWN_LOGGERS:
        logging.getLogger(name).setLevel(level)


def _own_records(record: logging.LogRecord) -> bool:
    """Whether a record comes from this project (others are third-party noise)."""
    return record.name.split(".", 1)[0] in OWN_LOGGERS
