"""Issue 18, items 17 and 18: every file cvtsim writes goes through
:mod:`cvtsim.io.files`, which never replaces a FIFO, a device node or a
symbolic link with a regular file (it writes through the first two and
follows the third), and gives a new file the umask's permissions while a
replaced one keeps its own."""

import errno
import os
import socket
import stat

import pytest

from cvtsim.io.files import place_file, write_new_file
from tests.support.files import mode, read_fifo

TEXT = "time [s],speed [m/s]\n0,0\n"


# -- non-regular files: written through, never replaced ----------------------------------

@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs FIFOs")
def test_a_fifo_is_written_through_not_replaced(tmp_path):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    got = []
    reader = read_fifo(fifo, got)
    write_new_file(fifo, TEXT, overwrite=True)
    reader.join(timeout=10)
    assert got == [TEXT.encode()]
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)
    assert os.listdir(tmp_path) == ["pipe"]  # no temporary left beside it


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs FIFOs")
def test_an_existing_fifo_is_still_refused_without_overwrite(tmp_path):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    with pytest.raises(FileExistsError):
        write_new_file(fifo, TEXT)
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)


@pytest.mark.skipif(not hasattr(os, "geteuid") or os.geteuid() != 0,
                    reason="making a device node needs root")
def test_a_character_device_is_written_through_not_replaced(tmp_path):
    null = tmp_path / "mynull"
    os.mknod(null, 0o666 | stat.S_IFCHR, os.makedev(1, 3))  # a null device of our own
    write_new_file(null, TEXT, overwrite=True)
    info = os.lstat(null)
    assert stat.S_ISCHR(info.st_mode) and info.st_rdev == os.makedev(1, 3)
    assert os.listdir(tmp_path) == ["mynull"]


@pytest.mark.skipif(not hasattr(socket, "AF_UNIX"), reason="needs Unix sockets")
def test_a_socket_is_refused_with_its_reason(tmp_path):
    path = tmp_path / "sock"
    server = socket.socket(socket.AF_UNIX)
    try:
        server.bind(str(path))
        with pytest.raises(OSError, match="neither a file, a FIFO nor a character device"):
            write_new_file(path, TEXT, overwrite=True)
        assert stat.S_ISSOCK(os.lstat(path).st_mode)
    finally:
        server.close()


# -- symbolic links: followed, never replaced --------------------------------------------

def test_a_symbolic_link_is_followed_and_kept(tmp_path):
    real = tmp_path / "real.csv"
    real.write_text("old\n")
    link = tmp_path / "link.csv"
    link.symlink_to("real.csv")
    write_new_file(link, TEXT, overwrite=True)
    assert link.is_symlink() and os.readlink(link) == "real.csv"
    assert real.read_text() == TEXT
    assert sorted(os.listdir(tmp_path)) == ["link.csv", "real.csv"]


def test_a_link_to_another_folder_writes_the_file_there(tmp_path):
    (tmp_path / "elsewhere").mkdir()
    real = tmp_path / "elsewhere" / "real.csv"
    real.write_text("old\n")
    link = tmp_path / "link.csv"
    link.symlink_to(real)
    write_new_file(link, TEXT, overwrite=True)
    assert link.is_symlink() and real.read_text() == TEXT
    assert os.listdir(tmp_path / "elsewhere") == ["real.csv"]


def test_a_dangling_link_exists_and_with_overwrite_makes_its_file(tmp_path):
    link = tmp_path / "link.csv"
    link.symlink_to("new.csv")
    with pytest.raises(FileExistsError):
        write_new_file(link, TEXT)
    write_new_file(link, TEXT, overwrite=True)
    assert link.is_symlink() and (tmp_path / "new.csv").read_text() == TEXT


def test_a_link_loop_is_refused_and_left_alone(tmp_path):
    (tmp_path / "a").symlink_to("b")
    (tmp_path / "b").symlink_to("a")
    with pytest.raises(OSError) as caught:
        write_new_file(tmp_path / "a", TEXT, overwrite=True)
    assert caught.value.errno == errno.ELOOP
    assert (tmp_path / "a").is_symlink() and os.readlink(tmp_path / "a") == "b"


def test_a_link_to_a_folder_is_a_folder(tmp_path):
    (tmp_path / "dir").mkdir()
    (tmp_path / "link").symlink_to("dir")
    with pytest.raises(IsADirectoryError):
        write_new_file(tmp_path / "link", TEXT, overwrite=True)


# -- permissions: the umask's for a new file, its own for a replaced one -----------------------

def test_a_new_file_gets_the_umasks_permissions(tmp_path, umask_027):
    write_new_file(tmp_path / "new.csv", TEXT)
    assert mode(tmp_path / "new.csv") == 0o640
    write_new_file(tmp_path / "bytes.png", b"\x89PNG")
    assert mode(tmp_path / "bytes.png") == 0o640


def test_a_replaced_file_keeps_its_permissions(tmp_path, umask_027):
    path = tmp_path / "car.toml"
    path.write_text("old\n")
    os.chmod(path, 0o604)
    write_new_file(path, TEXT, overwrite=True)
    assert path.read_text() == TEXT and mode(path) == 0o604


def test_a_file_replaced_through_a_link_keeps_its_permissions(tmp_path, umask_027):
    real = tmp_path / "real.csv"
    real.write_text("old\n")
    os.chmod(real, 0o664)
    (tmp_path / "link.csv").symlink_to("real.csv")
    write_new_file(tmp_path / "link.csv", TEXT, overwrite=True)
    assert mode(real) == 0o664


# -- a staged file moved into place (the report's files) ------------------------------------

def test_place_file_keeps_the_mode_follows_links_and_writes_through(tmp_path, umask_027):
    staging = tmp_path / "staging"
    staging.mkdir()

    def staged(name):
        path = staging / name
        path.write_text(TEXT)
        return path

    kept = tmp_path / "kept.csv"
    kept.write_text("old\n")
    os.chmod(kept, 0o644)
    place_file(staged("kept.csv"), kept, overwrite=True)
    assert kept.read_text() == TEXT and mode(kept) == 0o644

    real = tmp_path / "real.csv"
    real.write_text("old\n")
    (tmp_path / "link.csv").symlink_to("real.csv")
    place_file(staged("link.csv"), tmp_path / "link.csv", overwrite=True)
    assert (tmp_path / "link.csv").is_symlink() and real.read_text() == TEXT

    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    got = []
    reader = read_fifo(fifo, got)
    place_file(staged("pipe"), fifo, overwrite=True)
    reader.join(timeout=10)
    assert got == [TEXT.encode()] and stat.S_ISFIFO(os.lstat(fifo).st_mode)

    place_file(staged("new.csv"), tmp_path / "new.csv")
    assert mode(tmp_path / "new.csv") == 0o640
    with pytest.raises(FileExistsError):
        place_file(staged("again.csv"), tmp_path / "new.csv")
    assert os.listdir(staging) == ["again.csv"]  # left to its caller, which removes the folder
