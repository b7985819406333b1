"""Issue 18, item 18: a log figure (``compare-log --plot``, ``fit --plot``)
is written as every other file, with the umask's permissions (not mkstemp's
private 0600), a replaced one keeping its own, through a symbolic link."""

import os

from matplotlib.figure import Figure

from cvtsim.viz.log_plots import save_figure
from tests.support.files import mode


def test_a_saved_figure_honours_the_umask_and_keeps_a_replaced_files_mode(tmp_path, umask_027):
    figure = Figure()
    figure.add_subplot().plot([0, 1], [0, 1])
    path = tmp_path / "run.png"
    save_figure(figure, path)
    assert path.read_bytes().startswith(b"\x89PNG") and mode(path) == 0o640
    os.chmod(path, 0o644)
    save_figure(figure.axes[0], path)
    assert mode(path) == 0o644
    link = tmp_path / "link.svg"
    link.symlink_to("real.svg")
    save_figure(figure, link)
    assert link.is_symlink() and (tmp_path / "real.svg").read_text().lstrip().startswith("<?xml")
    assert sorted(os.listdir(tmp_path)) == ["link.svg", "real.svg", "run.png"]
