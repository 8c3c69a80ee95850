"""The one error type a user can cause: its message is a sentence, shown without traceback."""


class UserError(Exception):
    """Bad input or an expected failure the user must act on; the CLI exits with status 2."""
