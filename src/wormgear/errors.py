"""The one exception type the command line turns into a plain message (no traceback)."""


class UserError(Exception):
    """Bad input from the user: the message says what was wrong and what to do."""
