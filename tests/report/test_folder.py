"""Issue 18, items 17 and 18, for the report's folder: a report written into
an existing folder replaces its files as every file is replaced (a file keeps
its mode, a symbolic link is followed, a FIFO written through), and a new
folder and its files get the umask's permissions."""

import os
import stat

import pytest

from cvtsim.io.files import write_new_file
from cvtsim.report.folder import write_folder
from tests.support.files import mode, read_fifo


def writer(names):
    def write(staging):
        for name in names:
            write_new_file(staging / name, f"new {name}\n")
        return list(names)
    return write


def test_a_new_report_folder_and_its_files_get_the_umasks_permissions(tmp_path, umask_027):
    out = tmp_path / "review"
    write_folder(out, writer(["report.html", "table1.csv"]), overwrite=False)
    assert mode(out) == 0o750
    assert mode(out / "report.html") == mode(out / "table1.csv") == 0o640


def test_replaced_report_files_keep_their_mode_links_and_fifos(tmp_path, umask_027):
    out = tmp_path / "review"
    out.mkdir()
    (out / "table1.csv").write_text("old\n")
    os.chmod(out / "table1.csv", 0o644)
    (tmp_path / "shared.html").write_text("old\n")
    (out / "report.html").symlink_to(tmp_path / "shared.html")
    os.mkfifo(out / "sweep.csv")
    got = []
    reader = read_fifo(out / "sweep.csv", got)
    write_folder(out, writer(["table1.csv", "report.html", "sweep.csv"]), overwrite=True)
    reader.join(timeout=10)
    assert (out / "table1.csv").read_text() == "new table1.csv\n"
    assert mode(out / "table1.csv") == 0o644
    assert (out / "report.html").is_symlink()
    assert (tmp_path / "shared.html").read_text() == "new report.html\n"
    assert got == [b"new sweep.csv\n"] and stat.S_ISFIFO(os.lstat(out / "sweep.csv").st_mode)
    assert sorted(os.listdir(out)) == ["report.html", "sweep.csv", "table1.csv"]


def test_a_dangling_link_in_the_folder_is_not_replaced_without_overwrite(tmp_path):
    out = tmp_path / "review"
    out.mkdir()
    (out / "report.html").symlink_to("gone.html")
    with pytest.raises(FileExistsError, match="appeared while the report was made"):
        write_folder(out, writer(["report.html"]), overwrite=False)
    assert (out / "report.html").is_symlink() and not (out / "gone.html").exists()
