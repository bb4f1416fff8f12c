"""The ``groundsym`` command line: one subcommand per stage of the pipeline.

``main(argv) -> int`` is the composition root. Each subcommand lives in its own module
of this package with a ``register(subparsers)`` function; a handler takes the parsed
arguments and returns the exit code. A :class:`groundsym.errors.GroundsymError` becomes
its message on stderr and the exit code of its kind (see :mod:`groundsym.errors`);
never a traceback.

Start-up stays short: a subcommand's module is imported only when that subcommand runs
(:data:`COMMANDS` names each one's module), ``--version`` imports none of them, and only
the bare ``groundsym`` and ``groundsym --help`` (which list every subcommand) import all.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
from collections.abc import Callable, Sequence

from groundsym import __version__
from groundsym.errors import GroundsymError, InputError

Handler = Callable[[argparse.Namespace], int]

#: Arguments that name files a command writes, and files it reads.
OUTPUTS = ("output", "plot", "log")
INPUTS = ("memory", "kb", "scene", "domain", "symbols", "problem", "world", "files", "ontology")
#: Commands whose output may be their input: they edit it in place (``symbols add``).
IN_PLACE = frozenset({("symbols", "symbols")})

#: Modules of this package that add subcommands, in the order of the pipeline.
COMMAND_MODULES = ("memory", "corpus", "grounding", "pddl", "planning", "simulation", "run")

#: Each subcommand and the module of this package that registers it.
COMMANDS = {
    "memory": "memory",
    "corpus": "corpus",
    "ground": "grounding",
    "symbols": "grounding",
    "experiment": "grounding",
    "check": "pddl",
    "extend": "pddl",
    "plan": "planning",
    "problem": "planning",
    "world": "planning",
    "sim": "simulation",
    "explore": "simulation",
    "run": "run",
    "demo": "run",
}


def modules_for(argv: Sequence[str]) -> tuple[str, ...]:
    """Return the command modules argv needs: its subcommand's, none for --version, else all."""
    if argv and argv[0] in COMMANDS:
        return (COMMANDS[argv[0]],)
    if list(argv) == ["--version"]:
        return ()
    return COMMAND_MODULES


def build_parser(modules: Sequence[str] = COMMAND_MODULES) -> argparse.ArgumentParser:
    """Return the parser of the subcommands of modules (default: every subcommand)."""
    parser = argparse.ArgumentParser(
        prog="groundsym",
        description=(
            "Learn grounded location symbols (fridge, table, ...) from a robot's experience "
            "and common sense, plan with them in PDDL, and act in a PyBullet kitchen."
        ),
        epilog=(
            "exit codes: 0 ok, 1 internal error, 2 input error, 3 unsolvable, 4 timeout, "
            "5 planner error, 6 execution failed, 7 world error"
        ),
    )
    parser.add_argument("--version", action="version", version=f"groundsym {__version__}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in modules:
        importlib.import_module(f"{__name__}.{name}").register(subparsers)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line with argv (default: sys.argv[1:]) and return the exit code."""
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = build_parser(modules_for(argv))
    args = parser.parse_args(argv)
    handler: Handler | None = getattr(args, "handler", None)
    if handler is None:
        parser.print_help()
        return 2
    try:
        check_outputs(args)
        code = handler(args)
        sys.stdout.flush()  # a full device fails here, inside the command, not at exit
        return code
    except GroundsymError as exc:
        print(f"groundsym {args.command}: {exc}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        print(f"groundsym {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # The reader of our output went away (`groundsym memory show | head`): not an error
        # of ours. Point stdout at devnull so the interpreter's final flush stays quiet.
        _quiet_stdout()
        return 141
    except OSError as exc:
        # Writing the output failed (standard output on a full device, a file given with
        # -o that vanished): say where and why; anything else is a bug and is raised.
        from groundsym.files import WRITE_ERRORS

        where = exc.filename
        if where is None and exc.errno in WRITE_ERRORS:
            where = "standard output"  # files are written through groundsym.files, which says
        if where is None:
            raise
        print(f"groundsym {args.command}: {where}: cannot write: {exc.strerror}", file=sys.stderr)
        if where == "standard output":
            _quiet_stdout()
        return 2


def _quiet_stdout() -> None:
    """Point standard output at devnull, so that the interpreter's final flush stays quiet."""
    try:
        fileno = sys.stdout.fileno()
    except (OSError, ValueError):  # pragma: no cover - a captured stdout has no descriptor
        return
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, fileno)
    os.close(devnull)


def check_outputs(args: argparse.Namespace) -> None:
    """Raise InputError before any work when a file the command would write cannot be.

    Every output (``-o``, ``--plot``, ``--log``, ``explore --observations``) must be
    ``-``, a device, a FIFO, or a file in a folder that exists and may be written; and
    it must not be a file the command reads (compared by inode: ``groundsym ground
    --memory m.db -o m.db`` would replace the memory with JSON). So a command that is
    refused has changed nothing.
    """
    from groundsym.files import check_writable, same_file

    def paths(names: Sequence[str]) -> list[tuple[str, str]]:
        found = []
        for name in names:
            value = getattr(args, name, None)
            for item in value if isinstance(value, list | tuple) else [value]:
                if isinstance(item, str | os.PathLike):
                    found.append((name, os.fspath(item)))
        return found

    inputs = paths(INPUTS)
    outputs = paths(OUTPUTS)
    if args.command == "memory":
        inputs += paths(("observations",))
    elif args.command == "explore":
        outputs += paths(("observations",))
    for out_name, out in outputs:
        flag = "-o" if out_name == "output" else f"--{out_name}"
        check_writable(out)
        for in_name, source in inputs:
            if (args.command, in_name) in IN_PLACE and out_name == "output":
                continue
            if same_file(out, source):
                raise InputError(
                    f"{out}: the output ({flag}) is the same file as the input {source}; "
                    "nothing was written: write the output elsewhere"
                )


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
