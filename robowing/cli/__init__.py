"""The ``robowing`` command line: the roof over every package, imported by nothing.

Each subcommand lives in its own module ``robowing/cli/<name>_command.py`` exposing
``add_parser(subparsers)`` (which registers the subcommand and sets ``func``) and is listed in
``COMMANDS``. Bad input anywhere below raises :class:`kinematics.config.InputError`; here it
becomes one line on stderr and exit status 2, never a traceback. ``robowing --version`` prints
the installed distribution's version; ``robowing`` with no command prints the help, exit 0
(nothing was asked, so nothing failed; a wrong command or option is argparse's exit 2). Any
other exception is a bug: one "internal error" line naming the file that holds the full
traceback, and exit status 1 (:func:`_internal_error`; docs/cli.md, "Errors and exit codes").
"""

from __future__ import annotations

import argparse
import errno
import importlib
import os
import re
import sys
import tempfile
import traceback

# One OpenBLAS thread per process unless the user asked for more, set before numpy is first
# imported (below): every command's matrices are small, and the sweep's and the study's
# parallelism is their worker processes. Left to its default (a thread per core), OpenBLAS's
# threads spin through scipy's import and the sweep's forked workers: ~0.2 s of the default
# sweep's ~2 s on 2 cores, ~0.4 CPU-s (docs/rig_model.md, "Fourth pass").
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from robowing import __version__  # noqa: E402
from robowing.kinematics.config import InputError  # noqa: E402

#: An ``OSError`` with one of these, naming a file, is the user's path refused by the system (a
#: name over 255 bytes, a loop of links, a file where a directory should be, no permission),
#: wherever below it surfaced: one line and exit 2, like any bad input.
_PATH_ERRNOS = frozenset({errno.ENAMETOOLONG, errno.ELOOP, errno.ENOTDIR, errno.EACCES, errno.EPERM, errno.ENOENT, errno.EISDIR, errno.ENXIO})

COMMANDS = ("run", "wing", "stability", "view", "sweep", "fit", "check", "recover", "flight", "study", "validate")


def one_line(text: str) -> str:
    """``text`` as one printable line: line breaks, tabs and other control characters in it (a
    path with a newline, an exception's multi-line message) written as escapes (``\\n``)."""
    if text.isprintable():
        return text
    return "".join(c if c.isprintable() else c.encode("unicode_escape").decode("ascii") for c in text)


def _nonempty(value: str) -> str:
    """Every untyped option and positional: an empty value is an error, not the default."""
    if not value.strip():
        raise argparse.ArgumentTypeError("must not be empty")
    return value


class _Parser(argparse.ArgumentParser):
    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        # argparse converts an argument without ``type=`` through the "None" type; registered
        # here, it reaches every string argument of every subcommand (groups share the registry).
        self.register("type", None, _nonempty)

    def error(self, message):  # argparse's usage errors: one line, exit 2
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="robowing", description="A virtual dynamically scaled robotic-wing rig.")
    parser.add_argument("--version", action="version", version=f"robowing {__version__}")
    sub = parser.add_subparsers(dest="command", parser_class=_Parser)
    sub.type = str  # the command line after the command name: each subcommand's parser checks it
    for name in COMMANDS:
        importlib.import_module(f"robowing.cli.{name}_command").add_parser(sub)
        p = sub.choices[name]
        if "--quiet" not in p._option_string_actions:  # every command takes --quiet: its progress lines off
            p.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    return parser


#: A parameter name at the start of an error (``freq_hz = 0.0 Hz: ...``, ``workers: ...``,
#: ``scheduler and scheduler_file: ...``): the layers below name their fields.
_FIELD_AT_START = re.compile(r"^([a-z][a-z0-9_]*)(?: and ([a-z][a-z0-9_]*))?(?= = |: | \(|$)")


def _as_typed(message: str, parser: argparse.ArgumentParser, args: argparse.Namespace) -> str:
    """``message`` with the field it starts with named as the option the user typed
    (``freq_hz`` -> ``--freq``, ``workers`` -> ``--workers``): the command's own options by
    their ``dest``, and the fields a command sets under another name (its ``field_options``)."""
    sub = next((a for a in parser._actions if isinstance(a, argparse._SubParsersAction)), None)
    command = sub.choices.get(args.command) if sub is not None else None
    if command is None:
        return message
    options = {a.dest: max(a.option_strings, key=len) for a in command._actions if a.option_strings and a.dest != "help"}
    options.update(getattr(args, "field_options", None) or {})

    def rename(m: re.Match) -> str:
        names = [n for n in m.groups() if n is not None]
        if not all(n in options for n in names):
            return m.group(0)
        return " and ".join(options[n] for n in names)

    return _FIELD_AT_START.sub(rename, message, count=1)


def main(argv: list[str] | None = None) -> int:
    args_in = sys.argv[1:] if argv is None else list(argv)
    if args_in == ["--version"]:  # what argparse's version action prints, without building every parser (~50 ms)
        print(f"robowing {__version__}")
        return 0
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # usage errors (one line, status 2) and --help (status 0)
        return int(exc.code or 0)
    if args.command is None:  # `robowing` alone: the help, on stdout
        parser.print_help()
        return 0
    try:
        code = args.func(args)
    except InputError as exc:
        print(one_line(f"robowing {args.command}: error: {_as_typed(str(exc), parser, args)}"), file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"robowing {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # the reader left (`robowing ... | head`): not a bug; 128 + SIGPIPE, as a filter
        try:  # so that the flush at exit is quiet too
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        except (OSError, ValueError):  # stdout is not a file (captured)
            pass
        return 141
    except OSError as exc:
        if exc.errno in _PATH_ERRNOS and exc.filename is not None:  # a path the system refuses
            print(one_line(f"robowing {args.command}: error: {os.fsdecode(exc.filename)}: {exc.strerror}"), file=sys.stderr)
            return 2
        return _internal_error(args.command, exc)
    except Exception as exc:  # a bug, not bad input: never exit 2, never a bare traceback
        return _internal_error(args.command, exc)
    return int(code or 0)


def _internal_error(command: str, exc: BaseException) -> int:
    """Write the traceback of ``exc`` to a new file in the temporary directory
    (``robowing-<command>-*.traceback.txt``), print one line that names it; exit status 1."""
    try:
        with tempfile.NamedTemporaryFile("w", prefix=f"robowing-{command}-", suffix=".traceback.txt", delete=False, encoding="utf-8") as f:
            traceback.print_exception(exc, file=f)
        where = f"traceback written to {f.name}"
    except OSError as err:  # nowhere to write it: say so, still one line
        where = f"traceback not written: {err.strerror or err}"
    msg = " ".join(str(exc).split())  # one line even for a multi-line message
    print(one_line(f"robowing {command}: internal error: {type(exc).__name__}: {msg} ({where})"), file=sys.stderr)
    return 1


if __name__ == "__main__":
    sys.exit(main())
