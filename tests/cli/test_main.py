"""The command line's shared rules: --help everywhere, usage errors as one line with status 2."""

import os
import subprocess
import sys

import pytest

from vass.cli.main import SUBCOMMANDS, build_parser, main


def _run(*args):
    return subprocess.run([sys.executable, "-m", "vass.cli.main", *args], capture_output=True,
                          text=True, timeout=120)


def test_top_level_help_lists_the_commands():
    result = _run("--help")
    assert result.returncode == 0
    for name in build_parser()._subparsers._group_actions[0].choices:
        assert name in result.stdout


def test_unknown_command_is_one_line_with_status_2():
    result = _run("no-such-command")
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("vass: error: ")
    assert "Traceback" not in result.stderr


@pytest.mark.parametrize("name", SUBCOMMANDS)
def test_every_command_is_registered_with_help(name, capsys):
    choices = build_parser()._subparsers._group_actions[0].choices
    if name not in choices:
        pytest.fail(f"vass {name} is not registered")
    with pytest.raises(SystemExit) as exc:
        main([name, "--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    assert "--quiet" in out and "--debug" in out


def test_version_is_printed_on_stdout_with_status_0(capsys):
    from vass.cli.main import _version

    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code in (0, None)
    captured = capsys.readouterr()
    assert captured.out == f"vass {_version()}\n" and captured.err == ""


def test_only_the_command_process_leaves_the_collector_out_of_its_exit(tmp_path):
    # main() with no argv is the process's command (the vass script, python -m): the collector
    # is frozen at exit; main(argv) (tests, a notebook) leaves the interpreter's collector be.
    # The probe's handler is registered before main's, so it runs after it (last in, first out).
    script = tmp_path / "probe.py"
    script.write_text(
        "import atexit, gc, os, sys\n"
        "from vass.cli.main import main\n"
        "atexit.register(lambda: print('frozen', gc.get_freeze_count() > 0, flush=True))\n"
        "sys.argv = ['vass', 'info', '--help']\n"
        "try:\n"
        "    main(None if os.environ['MODE'] == 'process' else ['info', '--help'])\n"
        "except SystemExit:\n"
        "    pass\n")
    for mode, frozen in (("process", True), ("call", False)):
        result = subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                                timeout=120, env={**os.environ, "MODE": mode})
        assert result.returncode == 0, result.stderr
        assert result.stdout.strip().splitlines()[-1] == f"frozen {frozen}"
