"""A symbolically linked output stays a link to an updated target, with no debris (issue 25, class 5)."""

import os

from typer.testing import CliRunner

from lateralline.cli import app
from lateralline.io.files import atomic_write, output_directory

runner = CliRunner()


def _debris(directory):
    return sorted(p.name for p in directory.iterdir() if p.name.startswith("."))


def test_cp_into_a_linked_directory_keeps_the_link(tmp_path):
    target = tmp_path / "real"
    target.mkdir()
    link = tmp_path / "link"
    link.symlink_to(target, target_is_directory=True)
    for _ in range(2):  # the first run fills the empty target, the second replaces the command's own output
        r = runner.invoke(app, ["cp", "circle", "--panels", "64", "--out", str(link)])
        assert r.exit_code == 0, r.output
        assert link.is_symlink() and os.readlink(link) == str(target)
        assert any(p.suffix == ".csv" or p.suffix == ".json" for p in target.iterdir())
        assert _debris(tmp_path) == []


def test_output_directory_and_atomic_write_through_links(tmp_path):
    target = tmp_path / "d"
    target.mkdir()
    (target / "old.txt").write_text("old")
    link = tmp_path / "l"
    link.symlink_to("d")  # relative link
    with output_directory(link, "test", force=True) as tmp:
        (tmp / "new.txt").write_text("new")
    assert link.is_symlink() and (target / "new.txt").read_text() == "new" and not (target / "old.txt").exists()
    f = tmp_path / "f.txt"
    f.write_text("a")
    fl = tmp_path / "fl.txt"
    fl.symlink_to(f)
    atomic_write(fl, lambda p: p.write_text("b"))
    assert fl.is_symlink() and f.read_text() == "b"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d", "f.txt", "fl.txt", "l"]
