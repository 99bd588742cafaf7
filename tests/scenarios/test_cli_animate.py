"""rrarm-sim --animate: animation.gif in the output folder, listed in the .rrarm-run marker, and
nothing else changed; without the flag no GIF; a plant that is not an arm gets a warning."""
from __future__ import annotations

import json

import pytest
from PIL import Image

from rrarm.cli.sim import main

GIF_MAGIC = b"GIF89a"


def run(capsys, *argv):
    code = main([*map(str, argv), "--no-progress", "--no-figures"])
    return code, capsys.readouterr()


@pytest.fixture(scope="module")
def pair(tmp_path_factory, paths):
    """computed_torque for 0.5 s (51 samples at output_dt 0.01) without and with --animate."""
    base = tmp_path_factory.mktemp("animate")
    scenario = paths.scenarios / "computed_torque.yaml"
    codes = [main([str(scenario), "--out", str(base / name), "--t-final", "0.5", "--no-progress", "--no-figures", *extra])
             for name, extra in (("plain", []), ("animated", ["--animate"]))]
    return codes, base / "plain", base / "animated"


def test_animate_writes_a_gif_with_several_frames(pair):
    codes, _, animated = pair
    assert codes == [0, 0]
    gif = animated / "animation.gif"
    assert gif.read_bytes()[:6] == GIF_MAGIC
    with Image.open(gif) as im:
        assert im.n_frames == 51                 # every sample: fewer than MAX_FRAMES


def test_the_marker_lists_the_gif_and_nothing_else_changes(pair):
    _, plain, animated = pair
    marker = json.loads((animated / ".rrarm-run").read_text())
    assert "animation.gif" in marker["files"]
    assert sorted(marker["files"]) == sorted([*json.loads((plain / ".rrarm-run").read_text())["files"], "animation.gif"])
    for name in ("timeseries.csv", "metrics.json"):
        assert (animated / name).read_bytes() == (plain / name).read_bytes()


def test_without_the_flag_there_is_no_gif(pair):
    _, plain, _ = pair
    assert not list(plain.glob("*.gif"))


def test_a_linear_plant_is_warned_about_and_still_written(tmp_path, capsys, paths):
    text = (paths.scenarios / "compare_linear.yaml").read_text()
    if "type: linear" not in text:
        pytest.skip("compare_linear.yaml no longer runs the linear plant")
    code, out = run(capsys, paths.scenarios / "compare_linear.yaml", "--out", tmp_path / "lin", "--t-final", "0.5",
                    "--animate")
    assert code == 0
    assert "no arm to draw" in out.err
    assert (tmp_path / "lin" / "metrics.json").is_file() and not list((tmp_path / "lin").glob("*.gif"))
