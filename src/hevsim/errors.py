"""The one error type for bad input: it names the file, the field and what was expected."""

from __future__ import annotations

import errno
import os

import numpy as np

ARGUMENT = "argument"  # the source of an error in a call's argument, named by the field
MAX_GOT_CHARS = 80     # a 100,000-character cell or a whole DataFrame is shown by its start only


def one_line(text: str, limit: int | None = None) -> str:
    """``text`` with every run of whitespace (newlines included) as one space, cut to ``limit``."""
    flat = " ".join(text.split())
    return flat if limit is None or len(flat) <= limit else flat[:limit - 3] + "..."


def expectation(rule: str) -> str:
    """A schema's rule between values ("soc_high must exceed soc_low") as what an error expected
    ("soc_high to exceed soc_low")."""
    return rule.replace(" must not ", " not to ", 1) if " must not " in rule else rule.replace(" must ", " to ", 1)


class InputError(ValueError):
    """Bad user input. ``str(error)`` is a single line: ``FILE: FIELD: expected EXPECTED[, got GOT]``.

    The command line prints that line and exits with status 2; the library raises it.
    """

    def __init__(self, source: str, field: str, expected: str, got: object | None = None):
        self.source = one_line(str(source))
        self.field = one_line(str(field))
        self.expected = one_line(expected)
        self.got = got
        message = f"{self.source}: {self.field}: expected {self.expected}"
        if got is not None:
            message += f", got {one_line(repr(got), MAX_GOT_CHARS)}"
        super().__init__(message)

    def on_command_line(self) -> str:
        """The line the command line prints: an argument named as its option (``--dt``)."""
        if self.source != ARGUMENT:
            return str(self)
        return str(self).replace(f"{ARGUMENT}: {self.field}", "--" + self.field.replace("_", "-"), 1)


def bare_name_hint(text: str, suffix: str) -> str:
    """What an unknown bare name's error adds where a file of that name exists: a bare name is
    a shipped one's, and the file is read by a path that says it is one."""
    if not os.path.isfile(text):
        return ""
    return f" (a file is read by a path with a {suffix} suffix or a folder in it: {os.path.join(os.curdir, text)})"


def text_of(file_name: str) -> str:
    """A file's name as text that can be written anywhere: an undecodable byte of it (which Python
    reads as a lone surrogate, and no plot, UTF-8 file or strict terminal takes) as its escape, \\xff."""
    return os.fsencode(file_name).decode("utf-8", "backslashreplace")


def check_unmasked(source: str, field: str, values: object) -> None:
    """InputError for a NumPy masked array with values masked: NumPy's copy keeps the values under
    the mask, which would then be used as data."""
    if np.ma.is_masked(values):
        raise InputError(source, field, "numbers with none missing (no masked values)",
                         f"{np.ma.count_masked(values)} masked")


def check_path_name(path: str | os.PathLike) -> None:
    """InputError unless the operating system accepts ``path`` as a name (whether or not the
    file exists): not too long, no NUL, encodable in the file system's encoding."""
    try:
        os.stat(path)
    except (ValueError, UnicodeError) as error:  # a NUL, or an unpaired surrogate
        raise InputError(str(path).encode("utf-8", "backslashreplace").decode(), "file",
                         "a path the file system accepts", got=str(error)) from None
    except OSError as error:
        if error.errno in (errno.ENAMETOOLONG, errno.ELOOP):
            raise InputError(path, "file", f"a path the file system accepts ({error.strerror})") from None
