"""The one exception type the library raises for things a user can fix."""


class HaulError(Exception):
    """A problem with the user's input (a file, a profile, an option).

    The command line prints its message on one line and exits non-zero; it never shows
    a traceback. ``details`` holds one line per problem when there are several.
    """

    def __init__(self, message: str, details: list[str] | None = None):
        super().__init__(message)
        self.details = list(details or [])

    def __str__(self) -> str:
        head = super().__str__()
        if not self.details:
            return head
        return head + "\n" + "\n".join(f"  - {d}" for d in self.details)


class UsageError(HaulError):
    """A wrong option or option combination (exit code 2), as opposed to bad data."""
