"""The one error type for bad input: it names the file, the field and what was expected."""

from __future__ import annotations

ARGUMENT = "argument"  # the source of an error in a call's argument, named by the field

class InputError(ValueError):
    """Bad user input. ``str(error)`` is a single line: ``FILE: FIELD: expected EXPECTED[, got GOT]``.

    The command line prints that line and exits with status 2; the library raises it.
    """

    def __init__(self, source: str, field: str, expected: str, got: object | None = None):
        self.source = str(source)
        self.field = field
        self.expected = expected
        self.got = got
        message = f"{self.source}: {field}: expected {expected}"
        if got is not None:
            message += f", got {got!r}"
        super().__init__(message)

    def on_command_line(self) -> str:
        """The line the command line prints: an argument named as its option (``--dt``)."""
        if self.source != ARGUMENT:
            return str(self)
        return str(self).replace(f"{ARGUMENT}: {self.field}", "--" + self.field.replace("_", "-"), 1)
