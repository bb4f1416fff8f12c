import pytest

from executive.cli import main


def test_help_lists_exit_codes(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exit_:
        main(["--help"])
    assert exit_.value.code == 0
    assert "exit codes: 0 ok" in capsys.readouterr().out


def test_no_command_prints_help_and_fails(capsys: pytest.CaptureFixture[str]) -> None:
    assert main([]) == 2
    assert "usage: groundsym" in capsys.readouterr().out


def test_a_closed_pipe_ends_quietly_without_a_traceback() -> None:
    import subprocess
    import sys

    code = """
import argparse, sys
import executive.cli as cli

def flood(args):
    for _ in range(100_000):
        print("x" * 80)
    return 0

parser = argparse.ArgumentParser()
parser.set_defaults(handler=flood, command="flood")
cli.build_parser = lambda: parser
sys.exit(cli.main([]))
"""
    proc = subprocess.Popen(
        [sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE
    )
    assert proc.stdout is not None and proc.stderr is not None
    proc.stdout.read(10)
    proc.stdout.close()  # like `| head -c 10`
    err = proc.stderr.read().decode()
    assert proc.wait() == 141
    assert err == ""
