"""stm_vis_testkit.browser.match_reference, the one comparison every screenshot test uses: it
passes on the reference's own bytes, fails (keeping the picture and a diff) on another picture or
size, writes the reference and its README picture on request, and refuses to write in CI."""

from __future__ import annotations

import io

import pytest
from PIL import Image

from stm_vis_testkit import browser as bh


def png(colour, size=(40, 30)) -> bytes:
    out = io.BytesIO()
    Image.new("RGB", size, colour).save(out, format="PNG")
    return out.getvalue()


@pytest.fixture
def dirs(tmp_path, monkeypatch):
    ref, art = tmp_path / "reference", tmp_path / "artifacts"
    ref.mkdir()
    (tmp_path / "docs").mkdir()
    monkeypatch.setattr(bh, "REFERENCE_DIR", ref)
    monkeypatch.setattr(bh, "ARTIFACTS_DIR", art)
    monkeypatch.setattr(bh, "REPO_ROOT", tmp_path)
    monkeypatch.delenv("STM_VIS_UPDATE_SNAPSHOTS", raising=False)
    (ref / "shot.png").write_bytes(png("white"))
    return tmp_path


def check(actual: bytes, name: str = "shot.png") -> None:
    # threshold 0.1 (pixelmatch's default) and 0.1 % of pixels: as the browser tests use them
    bh.match_reference(actual, name, artifact="shot", threshold=0.1, max_fraction=0.001)


def test_the_same_picture_passes_and_keeps_nothing(dirs):
    check(png("white"))
    assert not (dirs / "artifacts").exists()


def test_another_picture_fails_and_keeps_it_with_a_diff(dirs):
    with pytest.raises(pytest.fail.Exception, match=r"1200 pixels \(100.000%\) differ"):
        check(png("black"))
    assert (dirs / "artifacts" / "shot.actual.png").read_bytes() == png("black")
    assert (dirs / "artifacts" / "shot.diff.png").is_file()


def test_another_size_fails_and_says_both_sizes(dirs):
    with pytest.raises(pytest.fail.Exception, match=r"\(40, 31\) differs from the reference's \(40, 30\)"):
        check(png("white", (40, 31)))


def test_a_missing_reference_says_how_to_make_one(dirs):
    with pytest.raises(AssertionError, match="STM_VIS_UPDATE_SNAPSHOTS=1"):
        check(png("white"), "absent.png")


def test_updating_writes_the_reference_and_the_readme_picture_that_shows_it(dirs, monkeypatch):
    monkeypatch.setenv("STM_VIS_UPDATE_SNAPSHOTS", "1")
    monkeypatch.delenv("CI", raising=False)
    name, doc = next(iter(bh.README_PICTURES.items()))
    check(png("red"), name)
    assert (dirs / "reference" / name).read_bytes() == png("red") == (dirs / doc).read_bytes()


def test_updating_is_refused_in_ci(dirs, monkeypatch):
    monkeypatch.setenv("STM_VIS_UPDATE_SNAPSHOTS", "1")
    monkeypatch.setenv("CI", "true")
    with pytest.raises(pytest.fail.Exception, match="refused in CI"):
        check(png("red"))
    assert (dirs / "reference" / "shot.png").read_bytes() == png("white")
