"""The package's own error type."""


class Lab3Error(Exception):
    """A problem with the user's input that the tools report as one line, no traceback."""
