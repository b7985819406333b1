"""Files written whole or not at all: into a temporary file beside the
target, then renamed into place, so that a reader never sees half a file and
an interrupted write leaves the old file as it was.

Every file cvtsim writes goes through here, so that it is treated one way:

* a new file gets the permissions of any new file (0666 less the umask), and
  a file replaced keeps its own;
* a symbolic link is followed: the file it points to is written (a dangling
  one makes that file), the link itself is never replaced;
* a FIFO or a character device (``/dev/null``, a pipe of the shell's ``>(...)``)
  is written through, never replaced by a regular file; any other kind of
  file (a block device, a socket) is refused.
"""

from __future__ import annotations

import errno
import os
import stat
import tempfile


def write_new_file(path, text: str | bytes, overwrite: bool = False) -> None:
    """Write ``text`` (UTF-8, newlines as given) or bytes to ``path`` whole or
    not at all: into a temporary file beside it, then moved into place, with
    the permissions of any new file (the umask's) or, replacing one, its own.
    A symbolic link is followed, a FIFO or character device written through
    (see the module). Raises :class:`FileExistsError` if ``path`` exists (a
    dangling link too) and ``overwrite`` is false (checked again as the file
    is moved into place: a hard link, which never replaces a file, where the
    file system has them), :class:`IsADirectoryError` if it is a folder, an
    :class:`OSError` for a file that cannot be written so."""
    data = text if isinstance(text, bytes) else text.encode("utf-8")
    path = os.fspath(path)
    target, info = writable_target(path, overwrite)
    if info is not None and not stat.S_ISREG(info.st_mode):
        write_through(target, data)
        return
    folder, name = os.path.split(target)
    fd, temporary = tempfile.mkstemp(dir=folder, prefix=f".{name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
        # mkstemp's file is private; a new file is not, a replaced one keeps its mode.
        os.chmod(temporary, 0o666 & ~umask() if info is None else stat.S_IMODE(info.st_mode))
        if overwrite:
            os.replace(temporary, target)
        else:
            _link_into_place(temporary, target)
    finally:
        if os.path.lexists(temporary):  # not moved, or linked: the temporary goes
            os.unlink(temporary)


def writable_target(path: str, overwrite: bool):
    """The file that writing ``path`` writes (``path`` with its symbolic links
    followed, absolute) and its :func:`os.stat` (None if it does not exist
    yet), or the error :func:`write_new_file` raises."""
    if path == "":  # (as open("") does; realpath would make it the current folder)
        raise FileNotFoundError(errno.ENOENT, os.strerror(errno.ENOENT), path)
    if os.path.isdir(path):
        raise IsADirectoryError(f"{path} is a folder; give a file name")
    if not overwrite and os.path.lexists(path):
        raise _exists(path)
    target = os.path.realpath(path)
    try:
        info = os.lstat(target)
    except FileNotFoundError:
        return target, None
    if stat.S_ISLNK(info.st_mode):  # what realpath leaves of a loop
        raise OSError(errno.ELOOP, os.strerror(errno.ELOOP), path)
    if stat.S_ISDIR(info.st_mode):
        raise IsADirectoryError(f"{path} is a folder; give a file name")
    if not (stat.S_ISREG(info.st_mode) or stat.S_ISFIFO(info.st_mode)
            or stat.S_ISCHR(info.st_mode)):
        raise OSError(errno.EINVAL, "neither a file, a FIFO nor a character device", path)
    return target, info


def write_through(target: str, data: bytes) -> None:
    """``data`` written into the FIFO or character device ``target`` as it
    is (never created, never replaced; a FIFO waits for its reader)."""
    fd = os.open(target, os.O_WRONLY)
    with os.fdopen(fd, "wb") as handle:
        handle.write(data)


def place_file(staged, path, overwrite: bool = False) -> None:
    """The file ``staged`` (written whole, in a folder on the same file system
    as ``path``) as ``path``, as :func:`write_new_file` would write its bytes:
    renamed into place where ``path`` is, or will be, a regular file of its
    own (keeping a replaced file's mode), else its bytes written through the
    link, FIFO or device."""
    staged, path = os.fspath(staged), os.fspath(path)
    target, info = writable_target(path, overwrite)
    if target != os.path.abspath(path) or (info is not None and not stat.S_ISREG(info.st_mode)):
        with open(staged, "rb") as handle:
            write_new_file(path, handle.read(), overwrite)
        os.unlink(staged)
        return
    if info is not None:
        os.chmod(staged, stat.S_IMODE(info.st_mode))
    if overwrite:
        os.replace(staged, target)
    else:
        _link_into_place(staged, target)
        if os.path.lexists(staged):
            os.unlink(staged)


def _exists(path: str) -> FileExistsError:
    return FileExistsError(f"{path} already exists; pass overwrite=True to replace it")


def _link_into_place(temporary: str, path: str) -> None:
    """``temporary`` as the new file ``path``, never over an existing one."""
    try:
        os.link(temporary, path)  # atomic, and never over an existing file
    except FileExistsError:
        raise _exists(path) from None
    except OSError:  # no hard links on this file system
        if os.path.lexists(path):
            raise _exists(path) from None
        os.replace(temporary, path)


def umask() -> int:
    """The process's file mode creation mask (read without changing it)."""
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_or_return(text: str, path, overwrite: bool = False) -> str | None:
    """``text`` when ``path`` is None, else :func:`write_new_file` and None."""
    if path is None:
        return text
    write_new_file(path, text, overwrite)
    return None
