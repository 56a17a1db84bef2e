"""The command line: help, version, usage errors."""

from __future__ import annotations

import subprocess

from flexwing_ros import __version__


def test_help_lists_commands(run_cli):
    code, out, _ = run_cli("--help")
    assert code == 0 and "config" in out and "bag" in out


def test_version(run_cli):
    code, out, _ = run_cli("--version")
    assert code == 0 and __version__ in out


def test_unknown_command_is_usage_error(run_cli):
    code, _, err = run_cli("fly")
    assert code == 2 and "invalid choice" in err


def test_missing_argument_is_usage_error(run_cli):
    code, _, err = run_cli("config", "check")
    assert code == 2 and "required" in err


def test_console_script_is_installed(python, tmp_path):
    from pathlib import Path

    exe = Path(python).parent / "flexwing"
    result = subprocess.run([str(exe), "config", "check", "--quiet", "config/meng2021.yaml"],
                            capture_output=True, text=True, cwd=Path(__file__).resolve().parent.parent)
    assert result.returncode == 0, result.stderr


def test_json_output_is_never_left_half_written(tmp_path, monkeypatch):
    """A full disk while writing --json leaves no partial file (and no temporary) behind."""
    import errno
    from pathlib import Path

    import pytest

    from flexwing_ros.outputs import write_json
    from flexwing_ros.errors import UsageError

    def half_then_full(self, text, *args, **kwargs):
        with open(self, "w") as f:
            f.write(text[: len(text) // 2])
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(Path, "write_text", half_then_full)
    target = tmp_path / "out" / "s.json"
    with pytest.raises(UsageError, match="cannot write JSON to .*No space left on device"):
        write_json(target, {"a": list(range(100))})
    assert list(target.parent.iterdir()) == []
