"""Output files: checked before the work, written atomically, kept when a late write fails.

Every file the library writes (results, figures, metrics tables, campaign reports)
goes through :func:`atomic_file`: the content is written to a hidden temporary file
in the target's folder, synced to disk and renamed over the target, so the target
is always either the old or the new complete file. Temporary files are named
``.<name>.pa<pid>-<host>-<token>.part``; every write into a folder first removes the
ones left there by processes of this machine that no longer run (killed during a
write). On Windows, where a process cannot be probed safely, none are removed.

:func:`check_output_file` and :func:`check_output_folder` tell, before any work,
whether an output can be written. :class:`Outputs` writes a command's outputs into
their folder or, once a write there fails, into a new folder in the temporary
directory, and then names both in one error.
"""

from __future__ import annotations

import contextlib
import os
import re
import secrets
import socket
import tempfile
import zlib
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any, TypeVar

from .exceptions import ParallelAdaptiveError

if TYPE_CHECKING:
    from matplotlib.figure import Figure

T = TypeVar("T")

_HOST = f"{zlib.crc32(socket.gethostname().encode()):08x}"
_TEMPORARY = re.compile(r"^\..+\.pa(\d+)-([0-9a-f]{8})-[0-9a-f]+\.part$")


class OutputError(ParallelAdaptiveError, OSError):
    """An output file or folder cannot be written.

    Attributes:
        path: The file or folder that could not be written.
        fallback: Folder the outputs were written to instead, if any.
    """

    def __init__(self, path: str | os.PathLike[str], message: str,
                 fallback: str | os.PathLike[str] | None = None) -> None:
        self.path = str(path)
        self.fallback = None if fallback is None else str(fallback)
        super().__init__(message)

    def __str__(self) -> str:  # OSError would format its arguments otherwise
        return self.args[0]


def reason_of(error: OSError) -> str:
    """What went wrong in a failed file-system call, without the path (e.g. "No space left on device")."""
    return error.strerror or str(error) or type(error).__name__


def _alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:  # another user's process, or no way to tell
        return True
    return True


def clean_stale_temporaries(folder: str | os.PathLike[str]) -> list[Path]:
    """Remove the temporary files that dead processes of this machine left in ``folder``.

    Only files named like this module's temporaries, with this host's tag and the
    id of a process that no longer runs, are removed; a folder that cannot be read
    is left as it is. Nothing is removed on Windows.

    Args:
        folder: The folder to clean.

    Returns:
        The files removed.
    """
    if os.name == "nt":
        return []
    removed = []
    try:
        entries = list(os.scandir(folder))
    except OSError:
        return removed
    for entry in entries:
        match = _TEMPORARY.match(entry.name)
        if match is None or match.group(2) != _HOST or _alive(int(match.group(1))):
            continue
        with contextlib.suppress(OSError):
            os.unlink(entry.path)
            removed.append(Path(entry.path))
    return removed


def _make_folder(folder: Path, target: Path) -> None:
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise OutputError(target, f"cannot write {target}: cannot make the folder {folder} ({reason_of(error)})") \
            from error


def _open_temporary(path: Path) -> tuple[int, Path]:
    """A new temporary file beside ``path``, with the usual permissions (umask)."""
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_BINARY", 0)
    while True:
        temporary = path.parent / f".{path.name}.pa{os.getpid()}-{_HOST}-{secrets.token_hex(4)}.part"
        try:
            return os.open(temporary, flags, 0o666), temporary
        except FileExistsError:
            continue


def _sync_folder(folder: Path) -> None:
    """Sync a folder's entries (the rename) to disk, where the system allows it."""
    try:
        handle = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(handle)
    except OSError:
        pass
    finally:
        os.close(handle)


@contextlib.contextmanager
def atomic_file(path: str | os.PathLike[str], text: bool = False,
                newline: str | None = None) -> Iterator[IO[Any]]:
    """Open a stream whose content replaces ``path`` atomically when the block ends.

    The folder is created. When the block raises, the target is untouched and the
    temporary file removed. A failure of the file system (``OSError``) is raised as
    :class:`OutputError` naming ``path``; other errors pass unchanged.

    Args:
        path: The file to write.
        text: Open a text stream (UTF-8) instead of a binary one.
        newline: ``newline`` of the text stream (see :func:`open`); ignored for a binary one.

    Yields:
        The stream to write the content to (``IO[bytes]``, or ``IO[str]`` with ``text``).

    Raises:
        OutputError: The folder cannot be made, or the file cannot be written,
            synced or renamed over the target.
    """
    path = Path(path)
    _make_folder(path.parent, path)
    clean_stale_temporaries(path.parent)
    try:
        handle, temporary = _open_temporary(path)
    except OSError as error:
        raise OutputError(path, f"cannot write {path}: {reason_of(error)}") from error
    try:
        with os.fdopen(handle, "w" if text else "wb", **({"encoding": "utf-8", "newline": newline} if text else {})) \
                as stream:
            yield stream
            stream.flush()
            os.fsync(stream.fileno())
        os.replace(temporary, path)
    except BaseException as error:
        with contextlib.suppress(OSError):
            os.unlink(temporary)
        if isinstance(error, OSError) and not isinstance(error, OutputError):
            raise OutputError(path, f"cannot write {path}: {reason_of(error)}") from error
        raise
    _sync_folder(path.parent)


def write_text(path: str | os.PathLike[str], text: str, newline: str | None = None) -> Path:
    """Write a text file (UTF-8) atomically (see :func:`atomic_file`).

    Args:
        path: The file to write.
        text: Its whole content.
        newline: The stream's newline translation (``newline`` of :func:`open`): None
            writes the platform's line ends, ``""`` writes them unchanged.

    Returns:
        The path.

    Raises:
        OutputError: The file cannot be written.
    """
    with atomic_file(path, text=True, newline=newline) as stream:
        stream.write(text)
    return Path(path)


def save_figure(figure: Figure, path: str | os.PathLike[str], **options: Any) -> Path:
    """Save a matplotlib figure atomically, in the format of the file's suffix.

    Args:
        figure: The figure.
        path: The file to write; its suffix gives the format (PNG without one).
        **options: Keyword arguments of ``figure.savefig`` (e.g. ``dpi``).

    Returns:
        The path.

    Raises:
        OutputError: The file cannot be written.
    """
    path = Path(path)
    with atomic_file(path) as stream:
        figure.savefig(stream, format=path.suffix[1:] or "png", **options)
    return path


# -- checks before the work ------------------------------------------------------------
def _existing_folder(folder: Path, target: Path, option: str) -> Path:
    """The nearest existing ancestor of ``folder`` (itself included); refused if it is not a folder."""
    for candidate in (folder, *folder.parents):
        try:
            exists = candidate.exists()
        except OSError as error:
            raise OutputError(target, f"{option} {target}: cannot look into {candidate} ({reason_of(error)})") \
                from error
        if exists:
            if not candidate.is_dir():
                raise OutputError(target, f"{option} {target}: {candidate} is not a folder")
            return candidate
    return Path.cwd()


def _probe(folder: Path, target: Path, option: str) -> None:
    """Create and remove a temporary file in ``folder``: the one sure test of writing there."""
    try:
        handle, temporary = _open_temporary(folder / (target.name or "output"))
    except OSError as error:
        raise OutputError(target, f"{option} {target}: cannot write in {folder} ({reason_of(error)})") from error
    os.close(handle)
    with contextlib.suppress(OSError):
        os.unlink(temporary)


def check_output_file(path: str | os.PathLike[str], option: str = "output") -> Path:
    """Check, before any work, that the file ``path`` can be written (its folder made).

    Args:
        path: The file to be written.
        option: How the user named it (e.g. ``"--out"``), for the message.

    Returns:
        The path.

    Raises:
        OutputError: ``path`` is a folder, a parent is a file, or its folder is not writable.
    """
    path = Path(path)
    if path.is_dir():
        raise OutputError(path, f"{option} {path}: is a folder; give the path of a file to write")
    _probe(_existing_folder(path.parent, path, option), path, option)
    return path


def check_output_folder(path: str | os.PathLike[str], option: str = "output folder") -> Path:
    """Check, before any work, that files can be written in the folder ``path``.

    A missing folder is not made: the check writes in its nearest existing ancestor.

    Args:
        path: The folder the outputs go to (made later if missing).
        option: How the user named it (e.g. ``"--out"``), for the message.

    Returns:
        The path.

    Raises:
        OutputError: ``path`` or a parent is a file, or it (or the parent it would
            be made in) is not writable.
    """
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise OutputError(path, f"{option} {path}: is not a folder; give a folder")
    _probe(_existing_folder(path, path, option), path, option)
    return path


# -- a command's outputs, with a fallback folder ------------------------------------------
class Outputs:
    """Where a command writes its outputs: their folder, or a fallback once a write there fails.

    ``write(action)`` calls ``action(folder)``, which writes into the folder it is
    given and returns what it wrote. When it raises :class:`OutputError`, the
    action and every later one are done again in a new folder
    ``parallel_adaptive-<random>`` in the temporary directory, so nothing computed is
    lost; :meth:`finish` then raises one :class:`OutputError` that names the file
    that failed and the fallback folder.

    Args:
        folder: The folder the outputs belong in.
    """

    def __init__(self, folder: str | os.PathLike[str]) -> None:
        self.folder = Path(folder)
        self.fallback: Path | None = None
        self.failure: OutputError | None = None

    def write(self, action: Callable[[Path], T]) -> T:
        """``action(folder)`` in the output folder, or in the fallback folder.

        Args:
            action: Writes into the folder it is given and returns what it wrote.

        Returns:
            What ``action`` returned.

        Raises:
            OutputError: The fallback folder cannot be made, or writing there failed too.
        """
        if self.failure is None:
            try:
                return action(self.folder)
            except OutputError as error:
                self.failure = error
            try:
                self.fallback = Path(tempfile.mkdtemp(prefix="parallel_adaptive-"))
            except OSError as error:
                raise OutputError(self.failure.path, f"{self.failure}; no fallback folder could be made in "
                                  f"{tempfile.gettempdir()} either ({reason_of(error)})") from error
        if self.fallback is None:
            raise self.failure
        try:
            return action(self.fallback)
        except OutputError as error:
            raise OutputError(self.failure.path, f"{self.failure}; writing to the fallback folder "
                              f"{self.fallback} failed too ({error})") from error

    def finish(self) -> None:
        """Raise :class:`OutputError` if some output went to the fallback folder."""
        if self.failure is not None:
            raise OutputError(self.failure.path, f"{self.failure}; it and the outputs after it were written to "
                              f"{self.fallback}{os.sep} instead", self.fallback)
