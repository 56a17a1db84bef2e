"""Small CLI gaps: help texts, replay without --out, bag info on a folder that is not a bag."""

from __future__ import annotations

import pytest


@pytest.mark.parametrize("analysis", ["static-aero", "flutter", "lco", "gust"])
def test_every_config_argument_has_help(analysis, run_cli):
    code, out, _ = run_cli("analyze", analysis, "--help")
    assert code == 0
    positional = out.split("positional arguments:")[1].split("options:")[0]
    assert " ".join(positional.split()) == "CONFIG YAML config file"


def test_gust_subiterations_has_help(run_cli):
    code, out, _ = run_cli("analyze", "gust", "--help")
    assert code == 0
    text = " ".join(out.split())
    assert "--subiterations SUBITERATIONS predictor-corrector passes per step" in text


def test_bag_info_on_a_folder_that_is_not_a_bag_says_so(tmp_path, run_cli):
    (tmp_path / "notes").mkdir()
    (tmp_path / "notes" / "readme.txt").write_text("not a bag")
    code, _, err = run_cli("bag", "info", tmp_path / "notes")
    assert code == 2 and err.count("\n") == 1
    assert "is not a bag" in err and "reindex" not in err
    # a folder holding an .mcap but no metadata.yaml is a recording that died: reindex is advised
    (tmp_path / "died").mkdir()
    (tmp_path / "died" / "died.mcap").write_bytes(b"\x89MCAP0\r\n")
    code, _, err = run_cli("bag", "info", tmp_path / "died")
    assert code == 2 and "flexwing bag reindex" in err
