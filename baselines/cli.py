"""The ``uavplan`` command line: ``plan``, ``bench ...``, ``train``, ``evaluate``, ``export``, ``fly``.

Each sub-command lives in its own module, which exposes ``add_parser(subparsers)`` (registering
its arguments and ``set_defaults(func=run)``). Those modules import heavy dependencies (torch,
stable-baselines3, ray) inside ``run`` only, so ``uavplan plan`` never pays for them.

Bad user input never ends in a traceback: every argument is checked before any work starts
(argparse types, then the conventions every command shares: ``--seed`` is an integer >= 0,
``--out`` a directory that is writable or can be created), and a mistake is one line on stderr,
``uavplan COMMAND: error: <argument>: <what is allowed>``, with exit code 2. A command's ``run``
reports a later finding by raising ``SystemExit("uavplan COMMAND: ...")``; :func:`main` prints
it as that one line and raises :class:`UsageExit` (status 2, ``str()`` the message). A command
that needs an optional extra which is not installed raises :class:`baselines.errors.MissingExtra`
(:func:`baselines.extras.require`), printed the same way: one line naming the extra.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys

from baselines.cliargs import describe, out_dir_problem

# command -> module providing add_parser(subparsers) and run(args) -> int
COMMANDS = {
    "plan": "baselines.plan",
    "scenario": "baselines.scenario_cli",
    "bench": "baselines.bench.cli",
    "train": "baselines.rl.cli_train",
    "evaluate": "baselines.rl.cli_evaluate",
    "export": "baselines.export",
    "fly": "baselines.fly",
}

USAGE_ERROR = 2  # argparse's exit status for bad arguments; every user mistake uses it


class UsageExit(SystemExit):
    """Exit status 2 for a user mistake whose one-line message is already on stderr; ``str()`` is
    that message (so callers of :func:`main` and tests can read it)."""

    def __init__(self, message: str):
        super().__init__(message)
        self.code = USAGE_ERROR


class Parser(argparse.ArgumentParser):
    """argparse with a one-line error (no usage block): ``PROG: error: MESSAGE (see PROG --help)``."""

    def error(self, message: str):
        self.exit(USAGE_ERROR, f"{self.prog}: error: {message} (see '{self.prog} --help')\n")


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(prog="uavplan", description=describe(__doc__))
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name, module in COMMANDS.items():
        try:
            mod = importlib.import_module(module)
        except ModuleNotFoundError as exc:  # a sub-command whose extra is not installed
            if exc.name and exc.name.startswith(module.split(".")[0]):
                continue
            stub = sub.add_parser(name, help=f"(unavailable: {exc.name} is not installed)")
            stub.set_defaults(missing_package=exc.name)
            continue
        mod.add_parser(sub)
    return parser


def _command(args: argparse.Namespace) -> str:
    sub = getattr(args, "bench_command", None) or getattr(args, "scenario_command", None)
    return " ".join(["uavplan", args.command] + ([sub] if sub else []))


def check_common(args: argparse.Namespace) -> str | None:
    """The first problem with the arguments every command shares (``--seed``, ``--out``), or None."""
    seed = getattr(args, "seed", None)
    if isinstance(seed, int) and not isinstance(seed, bool) and seed < 0:
        return f"argument --seed: must be an integer >= 0, got {seed}"
    out = getattr(args, "out", None)
    if isinstance(out, str):  # "" too: it would write into the current directory
        problem = out_dir_problem(out)
        if problem:
            return f"argument --out: {problem}"
    return None


def _names_an_extra(exc: ImportError) -> bool:
    """True for the errors of the three packages that name a missing optional extra."""
    from baselines.errors import MissingExtra
    from optimizers.errors import MissingLibraryError
    from uavplan_env.errors import MissingExtraError

    return isinstance(exc, MissingExtra | MissingExtraError | MissingLibraryError)


def main(argv: list[str] | None = None) -> int:
    try:  # Ctrl-C while the sub-commands import (torch, SB3 can take seconds): one line, not a traceback
        parser = build_parser()
        args = parser.parse_args(argv)
    except KeyboardInterrupt:
        print("uavplan: interrupted", file=sys.stderr)
        return 130
    prog = _command(args)
    if getattr(args, "missing_package", None):
        parser.error(f"'{args.command}' needs the package '{args.missing_package}': pip install 'uavplan[rl,ray]'")
    problem = check_common(args)
    if problem:
        problem = f"{prog}: error: {problem}"
        print(problem, file=sys.stderr)
        raise UsageExit(problem)
    from uavplan_env.warmup import compile_notice

    try:
        # a numba compile (first run on a machine, or after an upgrade) is announced on stderr with its
        # duration, one line; --quiet silences it
        with compile_notice(enabled=not getattr(args, "quiet", False)):
            status = int(args.func(args) or 0)
        sys.stdout.flush()  # here, not at exit: a closed pipe is then caught below
        return status
    except ImportError as exc:  # an optional extra the command needs: one line naming it
        if not _names_an_extra(exc):
            raise
        message = f"{prog}: error: {exc}"
        print(message, file=sys.stderr)
        raise UsageExit(message) from None
    except SystemExit as exc:
        if isinstance(exc.code, str):  # a command's own one-line report of a user mistake
            print(exc.code, file=sys.stderr)
            raise UsageExit(exc.code) from None
        raise
    except KeyboardInterrupt:
        print(f"{prog}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # the reader went away (`uavplan ... | head`): stop quietly like other Unix tools; stdout goes
        # to /dev/null so the interpreter's final flush does not raise again (Python docs, signal)
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141


if __name__ == "__main__":
    sys.exit(main())
