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
cli.build_parser = lambda modules=(): parser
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


def test_the_command_table_names_every_subcommand_and_its_module() -> None:
    import argparse
    import importlib

    import executive.cli as cli

    found: dict[str, str] = {}
    for name in cli.COMMAND_MODULES:
        subparsers = argparse.ArgumentParser().add_subparsers()
        importlib.import_module(f"executive.cli.{name}").register(subparsers)
        found.update(dict.fromkeys(subparsers.choices, name))
    assert found == cli.COMMANDS


def test_help_lists_every_subcommand(capsys: pytest.CaptureFixture[str]) -> None:
    import executive.cli as cli

    with pytest.raises(SystemExit):
        main(["--help"])
    out = capsys.readouterr().out
    assert all(f"    {name} " in out or f"    {name}\n" in out for name in cli.COMMANDS)


def test_an_unknown_subcommand_is_told_with_every_choice(
    capsys: pytest.CaptureFixture[str],
) -> None:
    import executive.cli as cli

    with pytest.raises(SystemExit) as exit_:
        main(["chek", "domain.pddl"])
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert "invalid choice: 'chek'" in err
    assert all(repr(name) in err for name in cli.COMMANDS)


def test_a_subcommand_parses_with_only_its_own_module() -> None:
    import executive.cli as cli

    assert cli.modules_for(["check", "d.pddl"]) == ("pddl",)
    assert cli.modules_for(["--version"]) == ()
    assert cli.modules_for([]) == cli.COMMAND_MODULES
    assert cli.modules_for(["--help"]) == cli.COMMAND_MODULES
    args = cli.build_parser(("pddl",)).parse_args(["check", "d.pddl", "--at", "item-at"])
    assert (args.domain, args.problem, args.at) == ("d.pddl", None, "item-at")
