"""Files as users see them: the paths etkb shows, how it reads and how it writes.

Three promises live here, so that every command keeps them the same way:

* **Reads are bounded.** :func:`read_bounded` reads only regular files (a FIFO, a
  device or a folder is refused before a byte is read, so ``/dev/zero`` or a pipe
  with no writer can neither fill memory nor hang) and at most a given size.
* **Writes are atomic.** :func:`atomic_write` and :func:`atomic_open` write a
  temporary file in the same folder, flush and fsync it, and rename it over the
  target: a reader, or a process killed at any moment, sees the old file or the
  new one, never a partial one. The target's permissions are kept.
* **etkb never overwrites or deletes what it did not create.** Inside an
  :class:`OutputFolder` (every ``--out``), etkb keeps a list of the files it wrote,
  ``etkb-files.json``. It writes beside any other file without touching it, and
  refuses, with a message naming the file, to write over or delete a file that is
  not on that list.
"""

from __future__ import annotations

import contextlib
import contextvars
import errno
import io
import os
import stat
import time
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Any

from .errors import OutputConflictError, UnreadableFileError
from .rules import RULES_DIR

__all__ = ["display_path", "openable_path", "rule_files", "read_bounded", "atomic_write",
           "atomic_open", "atomic_figure", "write_text_atomic", "OutputFolder", "output_folder",
           "claim", "discard", "MANIFEST", "RULE_SUFFIX"]

RULE_SUFFIX = ".etr"

MANIFEST = "etkb-files.json"
"""The list of files etkb wrote in an output folder (relative paths, JSON)."""


def display_path(path: str | Path) -> str:
    """How a rule file's path is shown in explanations and stored as a rule's source.

    The shipped rule files, wherever the package is installed, read ``rules/...``;
    a file under the working folder reads relative to it; anything else as given.
    Machine-specific install paths thus never reach a knowledge base or a replay.
    """
    p = Path(path)
    try:
        resolved = p.resolve()
    except OSError:
        return str(path)
    for root, prefix in ((RULES_DIR, "rules/"), (Path.cwd().resolve(), "")):
        if resolved.is_relative_to(root):
            return prefix + resolved.relative_to(root).as_posix()
    return str(path)


def openable_path(shown: str | Path) -> str:
    """A rule file's shown or stored path (:func:`display_path`) as one that opens here.

    A path that exists from the working folder is kept; a shipped file (``rules/...``)
    that does not is given as its installed file, relative to the working folder
    when it lies under it; anything else as given.
    """
    text = str(shown)
    if Path(text).exists() or not text.startswith("rules/"):
        return text
    installed = RULES_DIR / text[len("rules/"):]
    if not installed.exists():
        return text
    resolved = installed.resolve()
    try:
        return resolved.relative_to(Path.cwd().resolve()).as_posix()
    except ValueError:
        return str(resolved)


def rule_files(paths: Iterable[str | Path], skipped: list[str] | None = None) -> list[str]:
    """``paths`` with each folder replaced by the ``*.etr`` files under it, sorted.

    Folders are searched recursively, skipping hidden ones (``.git``, ``.venv``);
    files and ``-`` (standard input) are kept as given, in the order given. Inside a
    folder no link is followed, whether it points into the folder or out of it: a
    linked folder is not entered and a linked file not read (its target, if it is in
    the folder, is found under its own name); each such link is added to ``skipped``.
    A path given by name is read, link or not: the user chose it.
    """
    out: list[str] = []
    for path in paths:
        # os.path.isdir: a name that cannot be looked at (too long, in a folder that
        # cannot be searched) is no folder; reading it says why.
        if str(path) != "-" and os.path.isdir(path):
            found = []
            for root, dirs, files in os.walk(path):  # followlinks=False: linked folders stay
                dirs[:] = sorted(d for d in dirs if not d.startswith("."))
                for name in [*dirs, *sorted(files)]:
                    full = os.path.join(root, name)
                    if os.path.islink(full):
                        if skipped is not None and (name in dirs or name.endswith(RULE_SUFFIX)):
                            skipped.append(full)
                    elif name.endswith(RULE_SUFFIX) and name not in dirs:
                        found.append(full)
            out += sorted(found)
        else:
            out.append(str(path))
    return out


# -- reading ------------------------------------------------------------------------


def _kind(mode: int) -> str:
    for test, name in ((stat.S_ISDIR, "a folder"), (stat.S_ISFIFO, "a FIFO (named pipe)"),
                       (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
                       (stat.S_ISSOCK, "a socket")):
        if test(mode):
            return name
    return "not a regular file"


def read_bounded(path: str | Path, limit: int, *, what: str = "file") -> bytes:
    """The bytes of the regular file ``path``, refusing more than ``limit`` bytes.

    The file is opened without blocking (a FIFO with no writer would otherwise
    hang the open) and checked with ``fstat`` before anything is read; at most
    ``limit + 1`` bytes are ever read, so a file that grows while being read is
    refused too. Raises :class:`~etkb.errors.UnreadableFileError` (an ``OSError``)
    naming the file, or the ``OSError`` of the open (no such file, permission).
    """
    name = os.fspath(path)
    fd = os.open(name, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            raise UnreadableFileError(f"{name}: {_kind(info.st_mode)}, not a regular {what}; "
                                      f"etkb reads only regular files")
        if info.st_size > limit:
            raise UnreadableFileError(f"{name}: {_size(info.st_size)}, larger than the "
                                      f"{_size(limit)} a {what} may have")
        os.set_blocking(fd, True)
        chunks, total = [], 0
        while total <= limit:
            chunk = os.read(fd, min(1 << 20, limit + 1 - total))
            if not chunk:
                break
            chunks.append(chunk)
            total += len(chunk)
    finally:
        os.close(fd)
    if total > limit:
        raise UnreadableFileError(f"{name}: larger than the {_size(limit)} a {what} may have")
    return b"".join(chunks)


def _size(n: int) -> str:
    return f"{n / (1024 * 1024):.0f} MB" if n >= 1024 * 1024 else f"{n:,} bytes"


# -- writing ------------------------------------------------------------------------


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _target(path: str | Path) -> Path:
    """Where a write to ``path`` lands: through a symbolic link to its target."""
    p = Path(path)
    return Path(os.path.realpath(p)) if p.is_symlink() else p


@contextmanager
def atomic_open(path: str | Path, mode: str = "w", *, encoding: str | None = "utf-8",
                newline: str | None = None) -> Iterator[IO[Any]]:
    """A file handle whose contents replace ``path`` atomically when the block ends.

    The data goes to a temporary file in the same folder; on a clean exit it is
    flushed, fsynced and renamed over ``path`` (the folder is fsynced too). If the
    block raises, or the process dies, ``path`` is untouched and the temporary file
    is removed (or, after a kill, left as a hidden ``.NAME.*.tmp`` beside it). An
    existing file keeps its identity: its permissions, its owner and group, its extended
    attributes (ACLs, labels), or the write is refused if they cannot be given to the
    new file; a new one gets the umask's. Refuses a target that is read-only, not a
    regular file, or has other hard links (a new file would split them: the other names
    would keep the old data). Inside an :class:`OutputFolder`, the target is first
    claimed (:func:`claim`).
    """
    if mode not in ("w", "wb"):
        raise ValueError(f"mode must be 'w' or 'wb', actual value: {mode!r}")
    target = _target(path)
    claim(target)
    try:
        info: os.stat_result | None = os.stat(target)
    except FileNotFoundError:
        info = None
    if info is not None:
        if not stat.S_ISREG(info.st_mode):
            raise OutputConflictError(f"{target}: {_kind(info.st_mode)}; etkb writes only "
                                      "regular files")
        if not os.access(target, os.W_OK):
            raise PermissionError(13, "the file is read-only; not changed", str(target))
        if info.st_nlink > 1:
            raise OutputConflictError(
                f"{target}: has {info.st_nlink} hard links, and replacing it would split "
                "them (the other names would keep the old contents); not changed")
    permissions = stat.S_IMODE(info.st_mode) if info is not None else 0o666 & ~_umask()
    folder = target.parent
    kept = "the file was left as it was" if info is not None else "no file was written"
    import tempfile  # loaded by the commands that write, not by those that only read

    try:
        fd, tmp = tempfile.mkstemp(dir=folder, prefix=f".{target.name}.", suffix=".tmp")
    except OSError as err:
        raise _unwritten(err, target, kept) from None
    try:
        handle: IO[Any] = (os.fdopen(fd, "wb") if mode == "wb" else
                           os.fdopen(fd, "w", encoding=encoding, newline=newline))
        with handle:
            yield handle
            handle.flush()
            os.fsync(handle.fileno())
        if info is not None:
            _same_owner(tmp, info, target)
        os.chmod(tmp, permissions)  # after chown, which clears set-id bits
        if info is not None:
            _same_attributes(tmp, target)  # after chmod: an ACL sets the group's bits
        os.replace(tmp, target)
    except BaseException as err:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        if isinstance(err, OSError) and not isinstance(err, OutputConflictError) and \
                err.filename in (None, tmp):
            raise _unwritten(err, target, kept) from None
        raise
    _fsync_folder(folder)


def _same_owner(tmp: str, info: os.stat_result, target: Path) -> None:
    """Give the new file ``tmp`` the owner and group of the file it replaces, or refuse."""
    mine = os.stat(tmp)
    if (mine.st_uid, mine.st_gid) == (info.st_uid, info.st_gid):
        return
    try:
        os.chown(tmp, info.st_uid, info.st_gid)
    except PermissionError:
        raise OutputConflictError(
            f"{target}: belongs to user {info.st_uid}, group {info.st_gid}, and a new file "
            f"written now would belong to user {mine.st_uid}, group {mine.st_gid}; not "
            "changed") from None


def _same_attributes(tmp: str, target: Path) -> None:
    """Give ``tmp`` every extended attribute of ``target`` (its ACLs, its labels, a
    user's notes), or refuse: a replaced file would silently lose them."""
    try:
        names = os.listxattr(target)
    except OSError as err:
        if err.errno in (errno.ENOTSUP, errno.ENOSYS):
            return  # a file system without extended attributes: there are none to keep
        raise
    for name in names:
        try:
            os.setxattr(tmp, name, os.getxattr(target, name))
        except OSError as err:
            raise OutputConflictError(
                f"{target}: its extended attribute {name!r} cannot be given to a new file "
                f"({err.strerror or err}), and replacing the file would lose it; not "
                "changed") from None


def _unwritten(err: OSError, target: Path, kept: str) -> OSError:
    """``err`` (a full disk, a write that failed) naming the file that was not written
    and what was kept, instead of the temporary file or nothing."""
    return OSError(err.errno, f"could not be written ({err.strerror or err}); {kept}",
                   str(target))


_FULL = (errno.ENOSPC, errno.EDQUOT, errno.EFBIG)
"""A write the disk could not take: no room, over a quota or the largest file allowed."""


def _unwritten_error(error: object) -> bool:
    """Did ``error`` stop a run because the disk could not take a write?"""
    from .errors import KnowledgeBaseWriteError

    if isinstance(error, KnowledgeBaseWriteError):
        return True
    return isinstance(error, OSError) and error.errno in _FULL and error.filename is not None


def _with_note(error: object, note: str) -> BaseException:
    """``error`` (a full disk's) saying also what its run left in the output folder."""
    from .errors import KnowledgeBaseWriteError

    if isinstance(error, KnowledgeBaseWriteError):
        return KnowledgeBaseWriteError(f"{error}; {note}", error.reason)
    assert isinstance(error, OSError)
    return OSError(error.errno, f"{error.strerror}; {note}", error.filename)


def _fsync_folder(folder: Path) -> None:
    # The rename is durable only once the folder's entry is on disk; some file
    # systems cannot open a folder for that, which costs durability, not atomicity.
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def atomic_figure(figure: Any, path: str | Path, **options: Any) -> Path:
    """Save a matplotlib ``figure`` to ``path`` atomically, in the format of its suffix."""
    buffer = io.BytesIO()
    figure.savefig(buffer, format=Path(path).suffix.lstrip(".") or "png", **options)
    return atomic_write(path, buffer.getvalue())


def write_text_atomic(path: str | Path, text: str) -> None:
    """Write ``text`` (UTF-8) so that ``path`` holds the old text or the new, never half
    (:func:`atomic_write`)."""
    atomic_write(path, text)


def atomic_write(path: str | Path, data: str | bytes, *, encoding: str = "utf-8") -> Path:
    """Write ``data`` to ``path`` atomically (see :func:`atomic_open`); returns ``path``."""
    if isinstance(data, bytes):
        with atomic_open(path, "wb") as handle:
            handle.write(data)
    else:
        with atomic_open(path, "w", encoding=encoding, newline="") as handle:
            handle.write(data)
    return Path(path)


# -- output folders -------------------------------------------------------------------

_ACTIVE: contextvars.ContextVar[tuple[OutputFolder, ...]] = contextvars.ContextVar(
    "etkb_output_folders", default=())


class OutputFolder:
    """A folder etkb writes a run's files into (``--out``), never touching others' files.

    Used as a context manager around the run: while it is active, every
    :func:`atomic_write` under the folder, and every :func:`claim` (before a
    knowledge base is created, a figure saved), checks the target against the
    folder's list of files etkb wrote there (``etkb-files.json``): a file that
    exists and is not on the list is refused with :class:`OutputConflictError`,
    before a byte of it changes; one that is on the list, or new, is added to the
    list and written. :func:`discard` deletes only files on the list. Files etkb
    did not write stay byte-identical.

    >>> import tempfile
    >>> root = Path(tempfile.mkdtemp())
    >>> _ = (root / "notes.txt").write_text("mine")
    >>> with OutputFolder(root):
    ...     _ = atomic_write(root / "report.md", "etkb's")
    ...     atomic_write(root / "notes.txt", "overwritten?")
    Traceback (most recent call last):
    ...
    etkb.errors.OutputConflictError: ...notes.txt: exists and was not written by etkb ...
    >>> (root / "notes.txt").read_text()
    'mine'
    """

    def __init__(self, root: str | Path) -> None:
        self.root = Path(root)
        self._files: set[str] | None = None
        self._token: contextvars.Token[tuple[OutputFolder, ...]] | None = None
        self._made = False
        """This run made the folder (so it may take it away again, empty)."""
        self._started = 0
        """When the run began (ns): a file changed since then is this run's."""

    def __enter__(self) -> OutputFolder:
        if self.root.exists() and not self.root.is_dir():
            raise OutputConflictError(f"{self.root}: exists and is not a folder")
        self._made = not self.root.exists()
        self.root.mkdir(parents=True, exist_ok=True)
        self._files = self._load()
        self._started = time.time_ns()
        self._token = _ACTIVE.set((*_ACTIVE.get(), self))
        return self

    def __exit__(self, kind: object, error: object, trace: object) -> None:
        if self._token is not None:
            _ACTIVE.reset(self._token)
            self._token = None
        if error is None:
            return
        full = _unwritten_error(error)
        if full and self.manifest.exists():
            with contextlib.suppress(OSError, OutputConflictError):
                self.prune()  # the list names only the files that are there
                if self._made and not self._files:
                    self.manifest.unlink()
        if self._made:
            # A run refused before it wrote anything leaves no folder behind either
            # (only the one this run made, and only while it is empty).
            with contextlib.suppress(OSError):
                self.root.rmdir()
        if full:
            raise _with_note(error, self._kept())

    def _kept(self) -> str:
        """What a run stopped by a full disk leaves in the folder, in words."""
        if not self.root.exists():
            return f"the folder {self.root} was removed (this run made it and kept nothing in it)"
        mine = []
        for name in sorted(self._files or ()):
            try:
                if os.stat(self.root / name).st_mtime_ns >= self._started:
                    mine.append(name)
            except OSError:
                continue
        rest = "the other files there are as they were"
        if not mine:
            return f"this run wrote no file in {self.root}; {rest}"
        return f"{self.root} keeps {', '.join(mine)}, written by this run before it stopped; {rest}"

    @property
    def manifest(self) -> Path:
        return self.root / MANIFEST

    def _load(self) -> set[str]:
        import json

        if not self.manifest.exists():
            return set()
        try:
            data = json.loads(read_bounded(self.manifest, 16 * 1024 * 1024, what="file list"))
            files = data["files"]
            if not isinstance(files, list) or not all(isinstance(f, str) for f in files):
                raise TypeError
        except (ValueError, KeyError, TypeError):
            raise OutputConflictError(
                f"{self.manifest}: not etkb's list of the files it wrote here; etkb will not "
                "write into this folder (choose another --out)") from None
        return set(files)

    def _relative(self, path: Path) -> str | None:
        try:
            return Path(os.path.abspath(path)).relative_to(
                Path(os.path.abspath(self.root))).as_posix()
        except ValueError:
            return None

    def _names(self) -> set[str]:
        # The list, read on first use when the folder is used without being entered.
        if self._files is None:
            self._files = self._load()
        return self._files

    def owns(self, path: str | Path) -> bool:
        """True when etkb wrote ``path`` in this folder (it is on the list)."""
        rel = self._relative(Path(path))
        return rel is not None and rel in self._names()

    def check(self, path: str | Path) -> str | None:
        """Refuse ``path`` if it exists and etkb did not write it; its name in the list."""
        p = Path(path)
        rel = self._relative(p)
        if rel == MANIFEST:
            raise OutputConflictError(f"{p}: etkb's own list of files; not written over")
        if rel is None or rel in self._names():
            return rel
        if os.path.lexists(p):
            raise OutputConflictError(
                f"{p}: exists and was not written by etkb in {self.root}; etkb never overwrites "
                "or deletes a file it did not create (move it away, or choose another --out)")
        return rel

    def check_all(self, paths: Iterable[str | Path]) -> None:
        """Refuse the first of ``paths`` that exists and etkb did not write (:meth:`check`),
        before a byte is written: a run that would stop at its end stops before it starts."""
        for path in paths:
            self.check(path)

    def claim(self, path: str | Path) -> Path:
        """Take ``path`` (under the folder) for etkb: refuse a file etkb did not write.

        The folder it lies in (a sub-folder such as ``episodes/``) is made if missing,
        also when a file on the list was deleted together with its sub-folder.
        """
        p = Path(path)
        rel = self.check(p)
        if rel is None:
            return p
        p.parent.mkdir(parents=True, exist_ok=True)
        files = self._names()
        if rel in files:
            return p
        files.add(rel)
        self._save()
        return p

    def write(self, name: str, data: str | bytes) -> Path:
        """Write ``data`` atomically (:func:`atomic_write`) to ``name``, a path relative
        to the folder (``"episodes/episode-0001.jsonl"``), claimed first (:meth:`claim`)
        whether or not the folder is entered; returns the file's path."""
        parts = Path(name).parts
        if not parts or Path(name).is_absolute() or ".." in parts:
            raise ValueError(f"name must be a path inside the output folder, actual value: "
                             f"{name!r}")
        return atomic_write(self.claim(self.root / name), data)

    def discard(self, path: str | Path) -> None:
        """Delete ``path`` (and an SQLite file's ``-wal``/``-shm``) if etkb wrote it."""
        p = Path(path)
        if not os.path.lexists(p):
            return
        if not self.owns(p):
            raise OutputConflictError(
                f"{p}: exists and was not written by etkb in {self.root}; etkb never overwrites "
                "or deletes a file it did not create (move it away, or choose another --out)")
        for extra in (p, Path(f"{p}-wal"), Path(f"{p}-shm"), Path(f"{p}-journal")):
            try:
                extra.unlink()
            except FileNotFoundError:
                pass

    def prune(self) -> None:
        """Drop from the list the names whose files are gone (a scratch file a run wrote
        and deleted again); call it when every writer of the run is done, so that the
        list names only files that exist."""
        with _locked(self.root):
            files = set(self._files or ())
            if self.manifest.exists():
                files |= self._load()
            self._files = {f for f in files if os.path.lexists(self.root / f)}
            self._write_list()

    def _save(self) -> None:
        # Another process of the same run (a stage run beside the others) may have
        # added names since this one read the list: the list only grows, so the names
        # on disk are kept, under a lock on the folder, and the union written.
        with _locked(self.root):
            files = set(self._files or ())
            if self.manifest.exists():
                files |= self._load()
            self._files = files
            self._write_list()

    def _write_list(self) -> None:
        import json

        text = json.dumps({"format": "etkb-files", "files": sorted(self._files or ())},
                          indent=1) + "\n"
        with atomic_open(self.manifest, "w") as handle:
            handle.write(text)


@contextmanager
def _locked(folder: Path) -> Iterator[None]:
    """An exclusive lock on ``folder`` (``flock`` on the folder itself: no file is made)
    while the block runs; where the platform has no ``flock``, no lock."""
    try:
        import fcntl
    except ImportError:  # pragma: no cover - not POSIX
        yield
        return
    fd = os.open(folder, os.O_RDONLY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)  # closing the descriptor releases the lock


def _folder_of(path: Path) -> OutputFolder | None:
    for folder in reversed(_ACTIVE.get()):
        if folder._relative(path) is not None:
            return folder
    return None


@contextmanager
def output_folder(root: str | Path) -> Iterator[OutputFolder]:
    """``root`` as an :class:`OutputFolder`, or the active one that already holds it.

    For library functions that write a folder of their own files (a pipeline stage):
    run alone they keep their list in ``root``; inside a run's output folder, in its.
    """
    existing = _folder_of(Path(root))
    if existing is not None:
        yield existing
        return
    with OutputFolder(root) as folder:
        yield folder


def claim(path: str | Path) -> Path:
    """Take ``path`` for writing: inside an active :class:`OutputFolder`, refuse a file
    etkb did not write there; elsewhere (a file the user named) return it unchanged."""
    p = Path(path)
    folder = _folder_of(p)
    if folder is None or Path(os.path.abspath(p)) == Path(os.path.abspath(folder.manifest)):
        return p
    return folder.claim(p)


def discard(path: str | Path) -> None:
    """Delete ``path`` if etkb wrote it in the active output folder; else refuse.

    Outside every active output folder nothing is deleted and the call refuses:
    etkb deletes only what its list says it created.
    """
    p = Path(path)
    folder = _folder_of(p)
    if folder is None:
        if os.path.lexists(p):
            raise OutputConflictError(f"{p}: etkb deletes only files it wrote in an output "
                                      "folder; not deleted")
        return
    folder.discard(p)
