"""Error types shared by the base station."""


class InputError(ValueError):
    """Bad input from a user or a file: the message names the file, field or value at fault.

    The command line prints it plainly (no traceback) and exits with status 2.
    """
