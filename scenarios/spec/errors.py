"""Errors that reach the user as a message and exit code 2, never as a traceback."""


class InputError(Exception):
    """Bad input: a file, key or value the user must fix. The message says which and how."""
