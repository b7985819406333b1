"""Writing the report's folder whole or not at all: every file is staged in a
temporary folder (:func:`write_folder`), each written whole
(:func:`cvtsim.io.files.write_new_file`), then moved into place: a new
folder renamed whole, into an existing one file by file, each replaced whole
(:func:`cvtsim.io.files.place_file`: a replaced file keeps its mode, a link
is followed, a FIFO written through) and the folder's other files left alone."""

from __future__ import annotations

import base64
import io
import os
import shutil
import tempfile
from pathlib import Path

from cvtsim.io.files import place_file, umask, write_new_file


def write_folder(out: Path, write, overwrite: bool) -> list[str]:
    """Stage the files of ``out`` and move them into place: ``write(staging)``
    writes them into a temporary folder (inside ``out`` if it exists, on the
    same file system and writable if anything is; else beside the folder to be
    made) and returns their names; :func:`move_into_place` then moves them. The
    staging folder is gone at the end, whatever happened. Returns the names."""
    home = out if out.is_dir() else out.absolute().parent
    home.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=f".{out.absolute().name or 'report'}.",
                                    suffix=".tmp", dir=home))
    try:
        names = write(staging)
        move_into_place(staging, out, names, overwrite)
    finally:
        shutil.rmtree(staging, ignore_errors=True)  # gone already when renamed whole
    return names


def move_into_place(staging: Path, out: Path, names, overwrite: bool) -> None:
    """The staged report into ``out``: the whole folder renamed when ``out``
    does not exist yet, else file by file (each replaced whole)."""
    staging.chmod(0o777 & ~umask())  # mkdtemp's folder is private; a report folder is not
    if not out.exists():
        try:
            os.rename(staging, out)
            return
        except OSError:
            if not out.is_dir():  # not made meanwhile by someone else: a real failure
                raise
    out.mkdir(parents=True, exist_ok=True)
    for name in names:
        target = out / name
        if not overwrite and os.path.lexists(target):
            raise FileExistsError(f"{target} appeared while the report was made; "
                                  "pass overwrite=True to replace it")
        place_file(staging / name, target, overwrite=True)


def save_figure(fig, folder: Path, name: str, formats, dpi: int, done=None) -> str | None:
    """Save ``fig`` as ``folder/name.EXT`` in each of ``formats`` (each file
    whole), calling ``done()`` after each; return its PNG as base64 text, for
    the page (None if PNG is not among ``formats``)."""
    embedded = None
    for ext in formats:
        buffer = io.BytesIO()
        fig.savefig(buffer, format=ext, dpi=dpi)
        write_new_file(folder / f"{name}.{ext}", buffer.getvalue())
        if ext == "png":
            embedded = base64.b64encode(buffer.getvalue()).decode("ascii")
        if done is not None:
            done()
    return embedded
