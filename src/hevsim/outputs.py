"""The files a command writes, checked before anything runs: each is writable, of a type hevsim
can write, distinct from the others and from the inputs, and new unless overwriting was asked
for. A run that cannot save its result should fail in a second, not after the simulation."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from functools import cache
from pathlib import Path

from .errors import InputError

TRACE_SUFFIXES = (".csv", ".parquet")


@dataclass(frozen=True)
class Output:
    """A path given to an option (``--trace``, ``--plot``, ``--out``)."""

    option: str
    path: Path


@cache
def plot_suffixes() -> tuple[str, ...]:
    """The file name endings matplotlib's Agg canvas can write (``.png``, ``.svg``, ``.pdf``, ...)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    types = FigureCanvasAgg(Figure()).get_supported_filetypes()
    return tuple(sorted("." + suffix for suffix in types if suffix != "pgf"))  # pgf needs LaTeX installed


def check_suffix(output: Output, suffixes: tuple[str, ...], what: str) -> None:
    if output.path.suffix.lower() not in suffixes:
        raise InputError(output.path, output.option, f"a {what} file name ending in one of {', '.join(suffixes)}")


def check_files(outputs: list[Output], force: bool, inputs: list[Output] = ()) -> None:
    """Each output a new (or, with ``force``, an existing) writable file in an existing folder,
    no two on one file and none on an input file."""
    claimed = {same_file_key(given.path): given for given in inputs if is_file(given.path)}
    for output in outputs:
        check_file(output, force)
        key = same_file_key(output.path)
        if key in claimed:
            raise InputError(output.path, output.option, f"a file of its own (it is also {claimed[key].option})")
        claimed[key] = output


def is_file(path: Path) -> bool:
    """Whether ``path`` is an existing file; False for a name the file system refuses (its
    reader says why)."""
    try:
        return path.is_file()
    except (OSError, ValueError):
        return False


PACKAGE = Path(__file__).resolve().parent  # hevsim's own files: its vehicles, tables and cycles


def check_outside_package(output: Output) -> None:
    """An output anywhere but inside hevsim's own folder, even with ``--force``: an editable install's
    shipped cycle, vehicle or table (one the run does not read) had been overwritten by a trace."""
    try:
        key, package = same_file_key(output.path), os.path.normcase(str(PACKAGE))
        inside = key == package or key.startswith(package + os.sep)
    except ValueError:  # a NUL in the name: its reader says so
        return
    if inside:
        raise InputError(output.path, output.option, f"a path outside hevsim's own folder ({PACKAGE}: its shipped "
                                                     "files are not to be overwritten)")


def check_file(output: Output, force: bool) -> None:
    path, option = output.path, output.option
    with file_system_errors(output):
        check_outside_package(output)
        if path.is_dir():
            raise InputError(path, option, "a file name, not a folder")
        if path.exists() and not path.is_file():  # /dev/null, /dev/stdout: the file written would take its place
            raise InputError(path, option, "a regular file, not a pipe or device (the file written would replace it)")
        if (path.exists() or path.is_symlink()) and not force:  # a link to nothing would be replaced
            raise InputError(path, option, "a file that does not exist yet (use --force to overwrite it)")
        if path.exists() and not os.access(path, os.W_OK):
            raise InputError(path, option, "a file you may write (it is read-only)")
        check_name_length(output)
        check_folder_writable(output, path.parent if str(path.parent) else Path("."), create=False)


def check_folder(output: Output, force: bool) -> None:
    """A report folder: new (its missing parents are made), empty, or with ``force`` any folder."""
    path, option = output.path, output.option
    with file_system_errors(output):
        check_outside_package(output)
        if path.exists() and not path.is_dir():
            raise InputError(path, option, "a folder, not an existing file")
        if path.is_dir() and any(path.iterdir()) and not force:
            raise InputError(path, option, "an empty or new folder (use --force to overwrite the report)")
        check_name_length(output)
        check_folder_writable(output, path if path.is_dir() else path.parent, create=not path.is_dir())


def check_folder_writable(output: Output, folder: Path, create: bool) -> None:
    """``folder`` exists (or, with ``create``, can be made: its nearest existing ancestor is a
    folder) and may be written."""
    existing = folder
    while not existing.exists() and create and existing != existing.parent:
        existing = existing.parent
    if not existing.exists():
        raise InputError(output.path, output.option, f"a path in an existing folder ({existing} does not exist)")
    if not existing.is_dir():
        raise InputError(output.path, output.option, f"a path through folders only ({existing} is a file)")
    if not (os.access(existing, os.W_OK | os.X_OK) and may_make_a_file_in(existing)):
        raise InputError(output.path, output.option, f"a path in a folder you may write ({existing} is not)")


def may_make_a_file_in(folder: Path) -> bool:
    """Whether a file can be made in ``folder``, tried with one made and gone at once: the
    permission bits tell root it may write where the file system will not let anyone (``/sys``,
    a read-only mount), and a run would otherwise fail only once it is done."""
    try:
        with tempfile.TemporaryFile(dir=folder):
            return True
    except OSError:
        return False


def check_name_length(output: Output) -> None:
    longest = max((len(os.fsencode(part)) for part in output.path.parts), default=0)
    if longest > 255:  # NAME_MAX on every common file system
        raise InputError(output.path, output.option, "file and folder names of at most 255 bytes", longest)


@contextmanager
def file_system_errors(output: Output) -> Iterator[None]:
    """An OSError while checking (a name too long, a path through a file) as an InputError."""
    try:
        yield
    except OSError as error:
        raise InputError(output.path, output.option,
                         f"a path the file system accepts ({error.strerror or error})") from None


def same_file_key(path: Path) -> str:
    """One key for every spelling of one file (``./a.png``, ``a.png``, ``dir/../a.png``)."""
    try:
        return os.path.normcase(str(path.resolve()))
    except OSError:
        return os.path.normcase(os.path.abspath(path))


def phase_paths(path: Path, phases: tuple[str, ...]) -> list[Path]:
    """One file per phase of a multi-phase test (``run_ftp75_cold.png``), or ``path`` itself."""
    if len(phases) <= 1:
        return [path]
    return [path.with_name(f"{path.stem}_{phase}{path.suffix}") for phase in phases]


def require_parquet(output: Output) -> None:
    """pyarrow, if the file (a trace, a batch's table) is to be Parquet: an optional dependency,
    checked before the run."""
    if output.path.suffix.lower() == ".parquet":
        try:
            import pyarrow.parquet  # noqa: F401
        except ImportError:
            raise InputError(output.path, output.option, "a .csv name, or pyarrow installed to write Parquet "
                                                          "(pip install pyarrow)") from None


class TraceWriter:
    """Writes a trace chunk by chunk (DataFrames of the same columns) to CSV, or Parquet when the
    name ends in ``.parquet``: the file grows, the memory does not. The chunks go to a partial file
    beside the output, which replaces it only once the run has succeeded: a run that fails leaves
    no half-written trace and, under ``--force``, the file it would have replaced as it was. The
    partial file is a new one (``tempfile.mkstemp``): no file of the user's, nor one a link
    points to, is written in its place."""

    def __init__(self, output: Output):
        self.output = output
        self.partial: Path | None = None
        self.parquet = output.path.suffix.lower() == ".parquet"
        self.file = self.writer = None

    def open_partial(self) -> int:
        """A new, empty partial file beside the output, with the permissions a file created
        there would have (``mkstemp`` makes it private); its descriptor."""
        path = self.output.path
        descriptor, name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".partial", dir=path.parent)
        self.partial = Path(name)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(self.partial, 0o666 & ~umask)
        return descriptor

    def write(self, frame) -> None:
        with writing(self.output):
            if self.parquet:
                import pyarrow as pa
                import pyarrow.parquet as pq

                table = pa.Table.from_pandas(frame, preserve_index=False)
                if self.writer is None:
                    os.close(self.open_partial())
                    self.writer = pq.ParquetWriter(self.partial, table.schema)
                self.writer.write_table(table)
                return
            if self.file is None:
                self.file = os.fdopen(self.open_partial(), "w", encoding="utf-8", newline="")
                frame.to_csv(self.file, index=False)
            else:
                frame.to_csv(self.file, index=False, header=False)

    def close(self) -> None:
        with writing(self.output):
            for handle in (self.writer, self.file):
                if handle is not None:
                    handle.close()

    def __enter__(self) -> TraceWriter:
        return self

    def __exit__(self, kind, error, traceback) -> None:
        self.close()
        if self.partial is None:  # nothing written
            return
        if error is not None:
            self.partial.unlink(missing_ok=True)
            return
        with writing(self.output):
            os.replace(self.partial, self.output.path)


@contextmanager
def writing(output: Output) -> Iterator[None]:
    """An OSError while writing (the disk full, the folder gone) as an InputError naming the option."""
    try:
        yield
    except OSError as error:
        raise InputError(output.path, output.option, f"a writable path ({error.strerror or error})") from None
