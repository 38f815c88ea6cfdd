"""`brickwork guide OUT` rewrites the designer's files of an existing folder, atomically."""

from __future__ import annotations

import shutil

import pytest

from brickwork.cli.main import main

FILES = ("model.3dm", "preview.glb", "assembly.html")


def test_guide_rewrites_the_build_files_byte_for_byte(folders, tmp_path, capsys):
    out = folders("ring")
    copy = tmp_path / "copy"
    shutil.copytree(out, copy)
    for name in FILES:
        (copy / name).unlink()
    assert main(["guide", str(copy)]) == 0
    printed = capsys.readouterr().out
    for name in FILES:
        assert f"wrote {copy / name}" in printed
        assert (copy / name).read_bytes() == (out / name).read_bytes(), name
    assert sorted(p.name for p in copy.iterdir()) == sorted(p.name for p in out.iterdir())


def test_only_names_a_subset(folders, tmp_path):
    copy = tmp_path / "copy"
    shutil.copytree(folders("inch-wall"), copy)
    for name in FILES:
        (copy / name).unlink()
    assert main(["guide", str(copy), "--only", "glb"]) == 0
    assert [n for n in FILES if (copy / n).exists()] == ["preview.glb"]
    assert main(["guide", str(copy), "--only", "pdf"]) == 2


def test_not_a_folder_exits_2_and_writes_nothing(tmp_path, capsys):
    missing = tmp_path / "nothing"
    assert main(["guide", str(missing)]) == 2
    assert "no manifest.json" in capsys.readouterr().err
    assert not missing.exists()


def test_a_failed_write_leaves_the_old_file(folders, tmp_path, monkeypatch):
    copy = tmp_path / "copy"
    shutil.copytree(folders("inch-wall"), copy)
    before = (copy / "assembly.html").read_bytes()
    import brickwork.guide.page as page

    def broken(fh, guide):
        fh.write("<html>half a page")
        raise RuntimeError("disk on fire")

    monkeypatch.setattr(page, "write_page", broken)
    with pytest.raises(RuntimeError):
        main(["guide", str(copy), "--only", "guide"])
    assert (copy / "assembly.html").read_bytes() == before
    assert not [p.name for p in copy.iterdir() if p.name.startswith(".")]


def test_build_skips_named_writers(tmp_path):
    from brickwork.design import load_design
    from brickwork.pipeline import build

    design = load_design(None, {"rows": 1, "columns": 2})
    build(design, tmp_path / "out", workers=1, skip=frozenset({"rhino", "glb", "guide"}))
    assert not [n for n in FILES if (tmp_path / "out" / n).exists()]
