"""How ``coopnav run`` ends: its exit statuses and the ``RunError`` that carries one."""

from __future__ import annotations

from typing import Any

from coopnav_mav.errors import UserError

EXIT_REACHED = 0
"""The target was reached and both vehicles were seen on the ground, disarmed."""
EXIT_STOPPED = 1
"""The planner stopped short of the target; both vehicles are down."""
EXIT_ERROR = 2
"""Bad input, no vehicle, or an abort after which both vehicles are down (or never flew)."""
EXIT_AIRBORNE = 3
"""A vehicle may still be in the air (no link to it, or it did not land in time)."""


class RunError(UserError):
    """A mission that could not start or had to be aborted; one sentence for the user, the
    summary written to the mission log (if any) and the exit status it calls for."""

    def __init__(
        self, message: str, summary: dict[str, Any] | None = None, exit_status: int = EXIT_ERROR
    ) -> None:
        super().__init__(message)
        self.summary = summary
        self.exit_status = exit_status
