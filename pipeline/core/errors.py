"""Error types shared by every stage's command-line edge."""


class BadInput(Exception):
    """Input the user can fix: a missing or malformed file, NaNs, an impossible request.

    The CLI turns it into one line on stderr and exit status 2.
    """
