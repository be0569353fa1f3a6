"""The one exception type the library raises for things a user can fix."""


class HaulError(Exception):
    """A problem with the user's input (a file, a profile, an option).

    The command line prints its message on one line and exits non-zero; it never shows
    a traceback. ``details`` holds one line per problem when there are several.
    ``field`` names the option the problem concerns by its keyword (``speed``,
    ``ground``, ``max_gap``), as the library's functions take it; a message about an
    option begins with that name, which the command line replaces with the option's
    flag (``--speed``).
    """

    def __init__(self, message: str, details: list[str] | None = None, *, field: str | None = None):
        super().__init__(message)
        self.details = list(details or [])
        self.field = field

    def __str__(self) -> str:
        head = super().__str__()
        if not self.details:
            return head
        return head + "\n" + "\n".join(f"  - {d}" for d in self.details)


class UsageError(HaulError):
    """A wrong option or option combination (exit code 2), as opposed to bad data."""
