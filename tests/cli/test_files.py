"""Issue 18, items 17 and 18, from the command line, and a hostile pass over
the commands' file options: a FIFO, a device node or a symbolic link given
to ``--csv --force`` is written through or followed, never replaced; a new
file gets the umask's permissions, a replaced one keeps its own; a path in a
missing folder, a folder, an empty name give one line and exit 2; names with
spaces, non-ASCII letters or ``..`` work."""

import os
import stat

import pytest

from tests.support.cli import invoke, user_error
from tests.support.files import mode, read_fifo


def test_run_csv_force_writes_through_a_fifo(capsys, tmp_path):
    fifo = tmp_path / "pipe.csv"
    os.mkfifo(fifo)
    got = []
    reader = read_fifo(fifo, got)
    code, out, err = invoke(capsys, "run", "--csv", str(fifo), "--force")
    reader.join(timeout=30)
    assert code == 0, err
    assert got and got[0].startswith(b"time [s],distance [m],speed [m/s]")
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)


@pytest.mark.skipif(not hasattr(os, "geteuid") or os.geteuid() != 0,
                    reason="making a device node needs root")
def test_run_csv_force_keeps_a_device_node(capsys, tmp_path):
    null = tmp_path / "mynull"
    os.mknod(null, 0o666 | stat.S_IFCHR, os.makedev(1, 3))
    code, _, err = invoke(capsys, "run", "--csv", str(null), "--force")
    assert code == 0, err
    assert stat.S_ISCHR(os.lstat(null).st_mode) and os.lstat(null).st_rdev == os.makedev(1, 3)


def test_run_csv_force_follows_a_symbolic_link(capsys, tmp_path):
    real = tmp_path / "real.csv"
    real.write_text("old\n")
    link = tmp_path / "link.csv"
    link.symlink_to("real.csv")
    code, _, err = invoke(capsys, "run", "--csv", str(link), "--force")
    assert code == 0, err
    assert link.is_symlink() and real.read_text().startswith("time [s],")


def test_csv_and_init_honour_the_umask_and_a_replaced_files_mode(capsys, tmp_path, umask_027):
    csv = tmp_path / "run.csv"
    assert invoke(capsys, "run", "--csv", str(csv))[0] == 0
    assert mode(csv) == 0o640
    os.chmod(csv, 0o644)
    assert invoke(capsys, "run", "--csv", str(csv), "--force")[0] == 0
    assert mode(csv) == 0o644
    car = tmp_path / "car.toml"
    assert invoke(capsys, "init", str(car))[0] == 0
    assert mode(car) == 0o640


def test_file_names_with_spaces_unicode_and_dot_dot_work(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "sub").mkdir()
    for name in ("a run é.csv", os.path.join("sub", "..", "up.csv")):
        code, _, err = invoke(capsys, "run", "--csv", name)
        assert code == 0, err
        assert os.path.isfile(name)
    assert invoke(capsys, "init", "my car é.toml")[0] == 0
    assert invoke(capsys, "init", os.path.join("sub", "..", "up.toml"))[0] == 0
    assert sorted(os.listdir(tmp_path)) == ["a run é.csv", "my car é.toml", "sub", "up.csv",
                                            "up.toml"]


def test_bad_file_paths_give_one_line(capsys, tmp_path):
    missing = tmp_path / "missing" / "x.csv"
    assert user_error(capsys, "run", "--csv", str(missing)) == (
        f"cvtsim: error: --csv = {missing}: cannot write (No such file or directory)")
    assert user_error(capsys, "run", "--csv", str(tmp_path)) == (
        f"cvtsim: error: --csv = {tmp_path}: is a directory; give a file name")
    assert user_error(capsys, "init", "") == "cvtsim: error: NAME.toml = '': give a file name"
    assert "does not exist" in user_error(capsys, "init", str(tmp_path / "missing" / "x.toml"))
    assert "is a folder" in user_error(capsys, "init", str(tmp_path))
