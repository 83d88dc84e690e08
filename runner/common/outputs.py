"""Output files that cannot clobber an input, cannot be written by two processes, and are
either complete or absent.

Usage::

    from kaxan.runner.common.outputs import atomic_output, open_locked, refuse_inputs

    refuse_inputs(csv_path, {"--fmu": fmu_path, "--scenario": scenario})  # OutputError if the same file
    f = open_locked(csv_path)        # streamed output (telemetry): exclusive lock, then truncate
    with atomic_output(png) as tmp:  # whole-file output: write tmp, renamed onto png on success
        fig.savefig(tmp)
    with exclusive(lock_path): ...   # a lock of its own for outputs made of several files

* :func:`open_locked` takes an exclusive, non-blocking ``flock`` *before* truncating, so a
  second writer is refused ("... is being written by another process") and the first
  writer's file stays intact;
* :func:`atomic_output` writes a temporary file beside the target and renames it into
  place (``os.replace``) only when the block succeeds: a full disk, a kill or an exception
  leaves the previous file (or none), never half a file, and no temporary file;
* :func:`refuse_inputs` compares an output with the command's inputs by identity
  (same inode, or the same path once resolved), so ``--telemetry X --fmu X`` is an error;
* every ``OSError`` becomes :class:`OutputError` naming the file and the reason;
* every output file gets one mode, :func:`output_mode`: what a plain ``open()`` gives
  (``0o666`` less the umask, 0644 under the usual umask 022), whether it was streamed,
  renamed into place from a private temporary file, or written by a library (a PNG, a
  Parquet file); only a secret says otherwise itself (the instructor's token file, 0600).
"""
from __future__ import annotations

import contextlib
import errno
import fcntl
import os
import stat
import tempfile
from pathlib import Path

from .errors import InputError, describe_os_error


class OutputError(InputError, OSError):
    """An output file that cannot be written (full disk, read-only, taken, an input)."""


def _umask() -> int:
    """This process' umask, read without changing it (``os.umask`` would, for every thread)."""
    try:
        with open("/proc/self/status", encoding="ascii") as f:
            for line in f:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    old = os.umask(0o022)
    os.umask(old)
    return old


def output_mode() -> int:
    """The permission bits of every output file: 0o666 less the umask (as ``open()`` makes)."""
    return 0o666 & ~_umask()


def _same(a: Path, b: Path) -> bool:
    try:
        return os.path.samefile(a, b)
    except (OSError, ValueError):
        return os.path.abspath(a) == os.path.abspath(b)


def refuse_inputs(output: str | Path, inputs: dict, what: str = "output") -> None:
    """OutputError when ``output`` is the same file as one of ``inputs`` ({label: path})."""
    out = Path(output)
    for label, path in inputs.items():
        if path is not None and _same(out, Path(path)):
            raise OutputError(f"{output}: refusing to write the {what} over {label} {path}, an "
                              "input of this command")


def make_parent(path: str | Path) -> None:
    """Create the directory of ``path`` (and its parents), or OutputError naming it."""
    parent = Path(path).parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        raise OutputError(f"{path}: cannot create the folder {parent}: a file of that name "
                          "is in the way") from None
    except OSError as exc:
        raise OutputError(f"{path}: cannot create its folder: {describe_os_error(exc)}") from None


def writable_dir(path: str | Path) -> Path:
    """Create the folder ``path`` when missing; OutputError if it cannot be or is a file."""
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise OutputError(f"{p}: not a folder (a file of that name exists)")
    make_parent(p / "x")
    return p


def _lock(fd: int, path) -> None:
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError as exc:
        if exc.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
            raise OutputError(f"{path}: is being written by another process (another kaxan "
                              "command?); choose another output or wait for it to finish") from None
        raise OutputError(describe_os_error(exc, path)) from None


def _open_for_writing(path) -> int:
    """os.open for writing; a FIFO without a reader is an error, not a hang."""
    flags = os.O_WRONLY | os.O_CREAT | getattr(os, "O_CLOEXEC", 0)
    try:
        fifo = stat.S_ISFIFO(os.stat(path).st_mode)
    except OSError:
        fifo = False
    if not fifo:
        return os.open(path, flags, 0o666)
    try:
        fd = os.open(path, flags | os.O_NONBLOCK)
    except OSError as exc:
        if exc.errno == errno.ENXIO:
            raise OutputError(f"{path}: a FIFO that no process reads") from None
        raise
    os.set_blocking(fd, True)
    return fd


def open_locked(path: str | Path, inputs: dict | None = None, keep: int | None = None):
    """Open ``path`` for writing text (UTF-8, newline='') under an exclusive lock, truncated
    (``keep``: to its first ``keep`` bytes, the file positioned at its end: appending).

    The lock lives as long as the returned file is open.  Refuses inputs (see
    :func:`refuse_inputs`) and a file another process holds open this way."""
    if inputs:
        refuse_inputs(path, inputs)
    make_parent(path)
    try:
        fd = _open_for_writing(path)
    except OutputError:
        raise
    except IsADirectoryError:
        raise OutputError(f"{path}: is a directory") from None
    except OSError as exc:
        raise OutputError(describe_os_error(exc, path)) from None
    try:
        if stat.S_ISREG(os.fstat(fd).st_mode):     # a device (/dev/null) is neither locked nor cut
            _lock(fd, path)
            os.ftruncate(fd, keep or 0)
            os.lseek(fd, 0, os.SEEK_END)
        return os.fdopen(fd, "w", newline="", encoding="utf-8")
    except OSError as exc:
        os.close(fd)
        if isinstance(exc, OutputError):
            raise
        raise OutputError(describe_os_error(exc, path)) from None
    except BaseException:
        os.close(fd)
        raise


@contextlib.contextmanager
def exclusive(lock_path: str | Path):
    """Hold an exclusive lock on ``lock_path`` (created, and removed at the end).

    For outputs made of several files that are each replaced atomically (a lock on one of
    them would not survive its replacement).  After locking, the file is checked to be
    still the one at ``lock_path`` (a previous holder may have removed it meanwhile)."""
    make_parent(lock_path)
    while True:
        try:
            fd = os.open(lock_path, os.O_RDWR | os.O_CREAT | getattr(os, "O_CLOEXEC", 0), 0o666)
        except OSError as exc:
            raise OutputError(describe_os_error(exc, lock_path)) from None
        try:
            _lock(fd, lock_path)
            try:
                same = os.path.samestat(os.fstat(fd), os.stat(lock_path))
            except FileNotFoundError:
                same = False
        except BaseException:
            os.close(fd)
            raise
        if same:
            break
        os.close(fd)
    try:
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()}\n".encode())
    except OSError:
        pass   # the pid is a courtesy for a person looking; the lock is what matters
    try:
        yield
    finally:
        with contextlib.suppress(OSError):
            os.unlink(lock_path)
        os.close(fd)


@contextlib.contextmanager
def atomic_output(path: str | Path, inputs: dict | None = None, shared: bool = False):
    """Yield a temporary path beside ``path`` (same suffix); rename it onto ``path`` on success
    (``shared``: with the permissions a new file gets under the umask, not the temporary
    file's 0600: a file made to be handed on, as ``kaxan export``'s).

    On any exception the temporary file is removed and ``path`` is untouched; an
    ``OSError`` (full disk, read-only folder ...) becomes :class:`OutputError` naming ``path``."""
    path = Path(path)
    if inputs:
        refuse_inputs(path, inputs)
    if path.is_dir():
        raise OutputError(f"{path}: is a directory")
    try:
        special = path.exists() and not stat.S_ISREG(os.stat(path).st_mode)
    except OSError:
        special = False
    if special:         # /dev/null, a FIFO: write into it; never rename a file over a device
        try:
            os.close(_open_for_writing(path))     # refuses a FIFO nobody reads (no hang)
        except OutputError:
            raise
        except OSError as exc:
            raise OutputError(describe_os_error(exc, path)) from None
        yield path
        return
    make_parent(path)
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=f".tmp{path.suffix}",
                                   dir=path.parent)
        try:
            os.fchmod(fd, output_mode())     # mkstemp makes 0600: the file gets the outputs' mode
        except OSError:
            os.unlink(tmp)
            raise
        finally:
            os.close(fd)
    except OSError as exc:
        raise OutputError(f"{path}: cannot write: {describe_os_error(exc, path.parent)}") from None
    try:
        yield Path(tmp)
        if shared:
            umask = os.umask(0)
            os.umask(umask)
            os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, path)
    except OSError as exc:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        if isinstance(exc, OutputError):
            raise
        raise OutputError(f"{path}: cannot write: {exc.strerror or exc}"
                          + (" (the disk is full)" if exc.errno == errno.ENOSPC else "")) from None
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def write_atomic(path: str | Path, data: str | bytes, inputs: dict | None = None) -> None:
    """Write ``data`` to ``path`` via :func:`atomic_output` (text as UTF-8), flushed to disk."""
    raw = data.encode("utf-8") if isinstance(data, str) else data
    with atomic_output(path, inputs) as tmp:
        try:
            with open(tmp, "wb") as f:
                f.write(raw)
                f.flush()
                if stat.S_ISREG(os.fstat(f.fileno()).st_mode):
                    os.fsync(f.fileno())
        except OSError as exc:
            if Path(tmp) == Path(path):     # a device written in place: name it here
                raise OutputError(describe_os_error(exc, path)) from None
            raise


def save_figure(fig, path: str | Path, inputs: dict | None = None, **savefig_kw) -> Path:
    """``fig.savefig`` through :func:`atomic_output`; the format follows the suffix (PNG when
    there is none) and an unknown one is an OutputError naming the file."""
    path = Path(path)
    if inputs:
        refuse_inputs(path, inputs)
    fmt = path.suffix.lstrip(".").lower() or "png"
    supported = fig.canvas.get_supported_filetypes()
    if fmt not in supported:
        raise OutputError(f"{path}: unknown figure format {fmt!r} (use one of "
                          f"{', '.join(sorted(supported))})")
    with atomic_output(path, inputs) as tmp:
        try:
            fig.savefig(tmp, format=fmt, **savefig_kw)
        except OSError as exc:
            if Path(tmp) == path:           # a device written in place (see atomic_output)
                raise OutputError(describe_os_error(exc, path)) from None
            raise
    return path


def save_image(image, path: str | Path, inputs: dict | None = None) -> Path:
    """A PIL image through :func:`atomic_output`; the format follows the suffix (PNG when
    there is none) and an unknown one is an OutputError naming the file."""
    from PIL import Image

    path = Path(path)
    if inputs:
        refuse_inputs(path, inputs)
    fmt = Image.registered_extensions().get(path.suffix.lower(), None) if path.suffix else "PNG"
    if fmt is None:
        raise OutputError(f"{path}: unknown image format {path.suffix!r} (use .png)")
    with atomic_output(path, inputs) as tmp:
        try:
            image.save(tmp, format=fmt)
        except OSError as exc:
            if Path(tmp) == path:
                raise OutputError(describe_os_error(exc, path)) from None
            raise
    return path
