"""The ``sphkit`` command.

Each subcommand is a function ``(args) -> exit code`` declared in the command
table with :func:`command`; :func:`build_parser` builds the argparse tree from
that table. To add ``sphkit study run``::

    @command("study", "run", help="run every case of a study", arguments=_study_run_arguments)
    def study_run(args: argparse.Namespace) -> int:
        registry = load_registry(args)
        study = load_study(args.file, registry)
        ...
        return ExitCode.OK

Only this module prints and exits: a :class:`~sphkit.contract.errors.SphkitError` becomes
its message on stderr and its exit code (a :class:`~sphkit.contract.errors.ConfigError`
one block per problem); anything else is reported as an internal error, with
the traceback when ``SPHKIT_DEBUG=1``.
"""

from __future__ import annotations

import argparse
import codecs
import json
import os
import signal
import sys
import threading
import traceback
import warnings
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TextIO

from sphkit import __version__
from sphkit.contract.components import CATEGORIES, Component
from sphkit.contract.errors import ConfigError, ExitCode, Problem, RegistryError, SphkitError, Terminated, printable
from sphkit.contract.output import OutputError
from sphkit.contract.registry import Entry, Registry, build_registry, import_plugin_modules, model_rows, nested_models, params_schema
from sphkit.results.report import write_report
from sphkit.run.progress import StudyProgress
from sphkit.run.root import is_study_root
from sphkit.study import Study, instantiate, load_study
from sphkit.study.diagnostics import did_you_mean, show
from sphkit.study.schema import first_line, study_json_schema
from sphkit.scaffold import SKELETON_CATEGORIES, write_skeleton

__all__ = ["COMMANDS", "GROUPS", "Command", "build_parser", "command", "load_registry", "main"]

#: Set to 1 to see the traceback of an internal error.
DEBUG_ENV = "SPHKIT_DEBUG"

Handler = Callable[[argparse.Namespace], int]
Arguments = Callable[[argparse.ArgumentParser], None]


@dataclass(frozen=True)
class Command:
    """One subcommand: the words that call it, its help, its arguments, its function."""

    words: tuple[str, ...]
    help: str
    run: Handler
    arguments: Arguments | None = None
    description: str | None = None


#: Command groups (the first word of a two-word command) and their help.
GROUPS: dict[str, str] = {
    "plugins": "list and describe the installed components",
    "study": "validate and run studies",
}

#: Every subcommand, in the order ``sphkit --help`` lists them.
COMMANDS: list[Command] = []


def command(
    *words: str, help: str, arguments: Arguments | None = None, description: str | None = None
) -> Callable[[Handler], Handler]:
    """Declare a subcommand (``@command("study", "validate", help=...)``)."""

    def register(run: Handler) -> Handler:
        COMMANDS.append(Command(tuple(words), help, run, arguments, description))
        return run

    return register


# -- shared helpers -------------------------------------------------------------------


def load_registry(args: argparse.Namespace, *, strict: bool = True) -> Registry:
    """The registry of the installed plugins and of those named with ``-p``.

    A plugin that fails to load is a warning on stderr; the others are used.
    With ``strict=False`` two plugins providing one name do not raise (see
    :attr:`Registry.conflicts`).
    """
    extra = import_plugin_modules(getattr(args, "plugins", None) or [], "sphkit -p")
    with warnings_on_stderr():
        return build_registry(plugins=extra, strict=strict)


@contextmanager
def warnings_on_stderr() -> Iterator[None]:
    """Print the warnings raised inside (a plugin that fails to load, a case whose
    results cannot be read) as ``sphkit: warning:`` lines on stderr."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        yield
    for warning in caught:
        say(f"sphkit: warning: {warning.message}", sys.stderr)


def table(rows: Sequence[Sequence[str]], header: Sequence[str] | None = None, indent: str = "  ") -> str:
    """Rows as left-aligned columns (the last column is not padded)."""
    all_rows = [list(header)] if header else []
    all_rows += [list(r) for r in rows]
    if not all_rows:
        return ""
    widths = [max(len(r[i]) for r in all_rows if i < len(r)) for i in range(max(len(r) for r in all_rows))]
    lines = []
    for row in all_rows:
        cells = [cell.ljust(widths[i]) if i < len(row) - 1 else cell for i, cell in enumerate(row)]
        lines.append((indent + "  ".join(cells)).rstrip())
    return "\n".join(lines)


# -- sphkit plugins ---------------------------------------------------------------------


def _plugins_list_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--category", choices=CATEGORIES, help="only this category")


@command("plugins", "list", help="list the installed components by category", arguments=_plugins_list_arguments)
def plugins_list(args: argparse.Namespace) -> int:
    """List the components; a name two plugins provide is listed under its first provider,
    the clash is printed on stderr and the exit code is 2 (every other command refuses to run)."""
    registry = load_registry(args, strict=False)
    categories = [args.category] if args.category else list(CATEGORIES)
    rows: list[tuple[str, list[Entry]]] = [(c, list(registry.entries(c))) for c in categories]
    shown = [(c, entries) for c, entries in rows if entries or args.category]
    if not shown:
        print("no components are installed")
        return ExitCode.OK
    width = max((len(e.name) for _, entries in shown for e in entries), default=0)
    for category, entries in shown:
        print(category)
        if not entries:
            print(f"  (no {category} components are installed)")
        for entry in entries:
            description = first_line(entry.component.description)
            print(f"  {entry.name.ljust(width)}  {description}  [{entry.provider}]")
    for conflict in registry.conflicts:
        print(f"sphkit: error: {conflict}", file=sys.stderr)
    return ExitCode.USAGE_ERROR if registry.conflicts else ExitCode.OK


def _plugins_show_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("name", metavar="NAME", help="a component name, e.g. cubic_spline")
    parser.add_argument("--category", choices=CATEGORIES, help="the category, when the name is in several")


@command("plugins", "show", help="describe one component and its parameters", arguments=_plugins_show_arguments)
def plugins_show(args: argparse.Namespace) -> int:
    registry = load_registry(args)
    if args.category:
        entry = registry.entry(args.category, args.name)
    else:
        found = registry.find(args.name)
        if not found:
            hint = did_you_mean(args.name, registry.all_names())
            raise RegistryError(
                f"no installed component is called {args.name!r}{hint} "
                "Run `sphkit plugins list` to see them all."
            )
        if len(found) > 1:
            cats = ", ".join(e.category for e in found)
            raise RegistryError(
                f"{args.name!r} names components in several categories ({cats}); "
                f"choose one with --category, e.g. --category {found[0].category}"
            )
        entry = found[0]
    cls = entry.component
    print(f"{entry.name} ({entry.category})")
    print(table([("provider:", entry.provider), ("description:", cls.description), ("reference:", cls.reference)]))
    rows = [
        (
            p["name"],
            p["type"],
            "required" if p["required"] else show(p["default"]),
            p["description"],
        )
        for p in params_schema(cls)
    ]
    if rows:
        print("  parameters:")
        print(table(rows, header=("name", "type", "default", "description"), indent="    "))
        # a parameter that is a model (or a choice of models) shows each model's keys
        for fname, info in cls.Params.model_fields.items():
            for model in nested_models(info.annotation):
                sub = [
                    (r["name"], r["type"], "required" if r["required"] else show(r["default"]), r["description"])
                    for r in model_rows(model)
                ]
                print(f"  {fname}: {model.__name__}")
                print(table(sub, header=("key", "type", "default", "description"), indent="    "))
    else:
        print("  parameters:   none")
    return ExitCode.OK


def _plugins_new_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("name", metavar="NAME", help="the distribution's name, e.g. my-kernels (package my_kernels)")
    parser.add_argument(
        "--category", "-c", required=True, choices=SKELETON_CATEGORIES, help="the category of its component"
    )
    parser.add_argument(
        "--directory", "-d", default=".", metavar="DIR", help="where to write the package directory (default: here)"
    )
    parser.add_argument(
        "--component", metavar="COMPONENT", help="the component's registered name (default: the package name)"
    )


@command(
    "plugins",
    "new",
    help="write a skeleton plugin package with one working component and its conformance test",
    arguments=_plugins_new_arguments,
)
def plugins_new(args: argparse.Namespace) -> int:
    """Write ``DIR/NAME/``: pyproject.toml (entry point), the package, a test, a README.

    Refuses to write into an existing directory (exit code 2).
    """
    skeleton = write_skeleton(args.name, args.category, Path(args.directory), component=args.component)
    print(f"wrote {skeleton.root}/ with the {args.category} {skeleton.component!r}:")
    for path in skeleton.files:
        print(f"  {path.relative_to(skeleton.root.parent)}")
    print("next:")
    print(f"  pip install -e {skeleton.root}")
    print(f"  sphkit plugins show {skeleton.component}")
    print(f"  pytest {skeleton.root / 'tests'}")
    return ExitCode.OK


# -- sphkit study --------------------------------------------------------------------------

#: ``study validate`` lists at most this many cases.
CASES_SHOWN = 20


def _study_file_argument(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("file", metavar="FILE", help="the study's YAML file")


@command("study", "validate", help="check a study file and list its cases", arguments=_study_file_argument)
def study_validate(args: argparse.Namespace) -> int:
    registry = load_registry(args)
    study = load_study(args.file, registry)
    cases = study.cases()
    n_variants = len(study.variants)
    print(
        f"{args.file}: valid — {n_variants} variant{'s' if n_variants != 1 else ''}, "
        f"{len(cases)} case{'s' if len(cases) != 1 else ''}"
    )
    rows = [
        (case.id, case.variant, ", ".join(f"{k}={show(v, 30)}" for k, v in case.sweep.items()) or "-")
        for case in cases[:CASES_SHOWN]
    ]
    print(table(rows, header=("case", "variant", "sweep")))
    if len(cases) > CASES_SHOWN:
        print(f"  ... and {len(cases) - CASES_SHOWN} more")
    return ExitCode.OK


def _study_run_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("file", metavar="FILE", help="the study's YAML file")
    parser.add_argument("--output", "-o", metavar="DIR", help="results directory (default: the study's outputs.dir)")
    parser.add_argument("--only", metavar="VARIANT", action="append", help="run only this variant (repeatable)")
    parser.add_argument("--no-report", action="store_true", help="do not write the report at the end")
    parser.add_argument(
        "--executor", default="local", metavar="NAME", help="where the cases run: local (default) or dask, or a plugin's"
    )
    parser.add_argument(
        "--workers", "-j", type=int, metavar="N", help="cases at once (local: worker processes; default: one per core)"
    )
    parser.add_argument(
        "--threads", type=int, metavar="N", help="numba threads per case (local; default: cores // workers)"
    )
    parser.add_argument("--address", metavar="URL", help="the Dask scheduler, e.g. tcp://host:8786 (--executor dask)")
    parser.add_argument(
        "--rerun-failed", action="store_true", help="run again the cases recorded as failed, unstable or stopped"
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bars, one line per finished case")
    parser.add_argument(
        "--resume",
        action="store_true",
        help="continue interrupted cases from their last checkpoint (run.checkpoint_interval) instead of afresh",
    )
    parser.add_argument(
        "--strict", action="store_true", help="count unstable cases as failures in the exit code (default: an outcome)"
    )
    parser.add_argument(
        "--replace",
        action="store_true",
        help="run again the cases recorded for another configuration, replacing their results "
        "(without it such a run is refused, naming the cases and what changed)",
    )


def _output_root(study: Study, option: str | None) -> Path | None:
    """The root named with --output (``~`` expanded), or ``None``: the study's ``outputs.dir``."""
    return Path(option).expanduser() if option else None


def _executor(args: argparse.Namespace, registry: Registry) -> Component:
    """The executor component named by --executor, with --workers and --address."""
    spec: dict[str, Any] = {"name": args.executor}
    if args.workers is not None:
        if args.workers < 1:
            raise ConfigError([Problem("--workers must be at least 1", expected="a whole number >= 1", found=str(args.workers))])
        spec["workers"] = args.workers
    if args.threads is not None:
        if args.threads < 1:
            raise ConfigError([Problem("--threads must be at least 1", expected="a whole number >= 1", found=str(args.threads))])
        spec["threads"] = args.threads
    if args.address is not None:
        spec["address"] = args.address
    entry = registry.entry("executor", args.executor)
    for option, key in (("--workers", "workers"), ("--threads", "threads"), ("--address", "address")):
        if key in spec and key not in entry.component.Params.model_fields:
            raise ConfigError(
                [
                    Problem(
                        f"{option} is not an option of the {args.executor} executor",
                        expected=f"an option of {args.executor}: "
                        + ", ".join(f"--{k}" for k in entry.component.Params.model_fields if k in ("workers", "threads", "address")),
                    )
                ]
            )
    return instantiate(registry, "executor", spec, path=("--executor",))


@command("study", "run", help="run every case of a study and write its report", arguments=_study_run_arguments)
def study_run(args: argparse.Namespace) -> int:
    """Run the cases that are not done yet (a re-run resumes), then write the summary and report.

    Exit code 0 when every case reached an outcome (``completed``, or ``unstable``:
    both are results of a study) and the report was written; 1 when a case failed
    (an exception, an I/O error, a step or time limit), the study stopped on a
    fault (a full disk: at the first write it refuses, a lost executor) or the report
    could not be written; ``--strict`` counts ``unstable`` as a failure. Results of
    cases whose configuration changed since they ran are not replaced unless
    ``--replace`` (exit code 2, naming the cases and the keys that differ). The first
    Ctrl-C starts no further case and lets the running ones finish and be recorded;
    the second aborts them (they are discarded: the next run runs them again), as
    SIGTERM and SIGHUP do at once. Either way the summary of what finished is written
    (and, after Ctrl-C, the report) and the exit code is 130 (143 for SIGTERM, 129
    for SIGHUP).
    """
    # imported here: the engine (numba and the compiled kernels) costs every other command a second
    from sphkit.run.scheduler import Interrupts, graceful_interrupts, run_study, select_cases

    registry = load_registry(args)
    study = load_study(args.file, registry)
    executor = _executor(args, registry)
    root = _output_root(study, args.output)
    shown = root if root is not None else Path(study.outputs.dir)
    cases = select_cases(study, args.only)
    say(f"{study.name}: {len(cases)} case(s) into {shown}")
    progress = StudyProgress(len(cases), live=False if args.no_progress else None, echo=say)
    stop = Interrupts()

    def notify(text: str) -> None:
        progress.message(f"sphkit: {text}")

    with graceful_interrupts(stop, notify), warnings_on_stderr():
        run = run_study(
            study,
            registry,
            root,
            only=args.only,
            executor=executor,
            rerun_failed=args.rerun_failed,
            plugins=tuple(args.plugins or ()),
            stop=stop,
            progress=progress,
            resume=args.resume,
            replace=args.replace,
            echo=say,
        )
    code = ExitCode.OK
    stopped_now = stop.signum != signal.SIGINT  # SIGTERM or SIGHUP arrived: no report, their exit code
    if not args.no_report and run.results and not stopped_now:
        try:
            with warnings_on_stderr():
                path = write_report(
                    shown, registry, title=study.report.title, claim=study.report.claim, reference_points=study.report.reference_points
                )
            say(f"report: {path}")
        except OutputError as exc:
            say(
                f"sphkit: error: the report cannot be written: {exc}. The results are recorded; "
                f"`sphkit report {shown}` writes it once the fault is mended",
                sys.stderr,
            )
            code = ExitCode.CASES_FAILED
    for r in run.failed:
        say(f"sphkit: {r.case_id} {r.status}: {r.reason}", sys.stderr)
    if run.interrupted or stopped_now:
        if stopped_now:
            say(
                f"sphkit: stopped by {Terminated(stop.signum).name}: the running case(s) were discarded and no "
                "report was written; run the study again to resume",
                sys.stderr,
            )
        return ExitCode.for_signal(stop.signum)
    if run.fault:
        say(f"sphkit: error: the study stopped: {run.fault}; run it again to resume", sys.stderr)
        return ExitCode.CASES_FAILED
    return ExitCode.CASES_FAILED if run.errors(strict=args.strict) else code


@command(
    "study",
    "explain",
    help="show the assembled pipeline of every variant: stages, fields, what is left out",
    arguments=_study_file_argument,
)
def study_explain(args: argparse.Namespace) -> int:
    # imported here: the engine (numba and the compiled kernels) costs every other command a second
    from sphkit.run.case import build_simulation

    registry = load_registry(args)
    study = load_study(args.file, registry)
    seen: set[str] = set()
    for case in study.cases():
        if case.variant in seen:
            continue
        seen.add(case.variant)
        sim = build_simulation(case, registry)
        sch = case.scheme
        print(f"variant {case.variant} (case {case.id}):")
        print(
            f"  kernel {sch.kernel.name}, h = {sch.h_factor:g} x spacing = {sim.h:.4g} m; "
            f"integrator {sch.integrator.name} ({sim.integrator.evaluations_per_step} evaluation(s) per step); "
            f"time step {sch.timestep.mode}"
        )
        print(f"  scene: {sim.setup.summary}")
        print(sim.pipeline.explain())
        print(f"  energy balance: {_energy_verdict(sim)}")
        print(f"  metrics: {', '.join(m.name for m in sim.metrics)}")
        print(f"  watchdog: {_watchdog_text(sim)}")
        print()
    return ExitCode.OK


def _watchdog_text(sim: Any) -> str:
    """What stops a case as unstable and what only flags it, the particle-noise watch among them."""
    w = sim.watchdog
    lo, hi = w.density_band
    energy = f"total energy up by {w.energy_growth:g} of |E0|" if w.energy_growth is not None else "no energy check"
    stops = f"stops on NaN, density outside [{lo:g}, {hi:g}] rho0, time step below {w.dt_collapse:g} of the first, {energy}"
    if w.noise_growth is None:
        return stops + "; particle-noise watch off"
    column = w.noise_column
    recorded = any(m.name == "particle_noise" for m in sim.metrics) or column != "noise_fraction"
    watch = (
        f"particle noise ({column}) growing by more than {w.noise_growth:g}x within {w.noise_window:g} of t_end "
        + ("stops the case" if w.noise_stop else "is flagged in the report")
    )
    if not recorded:
        watch += " (not recorded: add the particle_noise metric)"
    return f"{stops}; {watch}"


def _energy_verdict(sim: Any) -> str:
    """One line on the scheme's energy balance: the measured residual and what the formulation declares."""
    residual = sim.initial_energy_balance
    chain = sim.pipeline.chain.corrections
    order = chain[-1].consistency_order if chain else None
    declared = sim.parts.formulation.conserves_energy(order)
    words = "pair work cancels (round-off)" if residual < 1e-12 else "the momentum and continuity equations do not balance"
    return (
        f"residual {residual:.2e} of the gross pressure power on a perturbed state, inviscid limit: {words}; "
        f"{sim.parts.formulation.name} declares {'conserving' if declared else 'not conserving'} energy with this kernel chain"
    )


def _study_schema_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--output", "-o", metavar="FILE", help="write the schema to FILE instead of printing it")


@command(
    "study",
    "schema",
    help="print the JSON Schema of study files, with the installed components (for editor completion)",
    arguments=_study_schema_arguments,
)
def study_schema(args: argparse.Namespace) -> int:
    """Print (or write) :func:`~sphkit.study.schema.study_json_schema` for the installed plugins."""
    registry = load_registry(args)
    text = json.dumps(study_json_schema(registry), indent=2, sort_keys=False) + "\n"
    if args.output:
        Path(args.output).write_text(text)
        print(f"schema: {args.output}")
    else:
        sys.stdout.write(text)
    return ExitCode.OK


def _report_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("directory", metavar="DIR", help="a study's results directory")
    parser.add_argument("--title", help="report title")


@command("report", help="regenerate a study's report from its stored results (runs nothing)", arguments=_report_arguments)
def report(args: argparse.Namespace) -> int:
    root = Path(args.directory)
    if not root.is_dir():
        raise SphkitError(f"{root}: no such results directory")
    if not is_study_root(root):
        raise SphkitError(
            f"{root} holds no study results (no case directory with a status.json); "
            "give the directory a `sphkit study run` wrote (its outputs.dir, or --output)"
        )
    registry = load_registry(args)
    with warnings_on_stderr():
        path = write_report(root, registry, title=args.title)  # an I/O fault: an OutputError
    print(f"report: {path}")
    return ExitCode.OK


# -- the parser and main -----------------------------------------------------------------------


def build_parser(commands: Sequence[Command] | None = None) -> argparse.ArgumentParser:
    """The argparse tree of the command table."""
    parser = argparse.ArgumentParser(
        prog="sphkit",
        description="sphkit: a pluggable research framework for Smoothed Particle Hydrodynamics.",
        epilog=f"Set {DEBUG_ENV}=1 to see the traceback of an internal error.",
    )
    parser.add_argument("--version", action="version", version=f"sphkit {__version__}")
    parser.add_argument(
        "-p",
        "--plugin",
        dest="plugins",
        action="append",
        metavar="MODULE",
        default=[],
        help="also load the plugin module MODULE (importable name); may be repeated",
    )
    parser.set_defaults(_parser=parser, _run=None)
    top = parser.add_subparsers(title="commands", metavar="COMMAND")
    groups: dict[str, argparse._SubParsersAction] = {}
    for cmd in COMMANDS if commands is None else commands:
        if len(cmd.words) == 1:
            sub = top.add_parser(cmd.words[0], help=cmd.help, description=cmd.description or cmd.help)
        else:
            group, word = cmd.words
            if group not in groups:
                group_parser = top.add_parser(group, help=GROUPS.get(group, ""), description=GROUPS.get(group))
                group_parser.set_defaults(_parser=group_parser, _run=None)
                groups[group] = group_parser.add_subparsers(title="commands", metavar="COMMAND")
            sub = groups[group].add_parser(word, help=cmd.help, description=cmd.description or cmd.help)
        if cmd.arguments is not None:
            cmd.arguments(sub)
        sub.set_defaults(_parser=sub, _run=cmd.run)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the ``sphkit`` command; returns the exit code."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help, --version and usage errors
        return exc.code if isinstance(exc.code, int) else ExitCode.USAGE_ERROR
    if args._run is None:  # a group without its subcommand
        args._parser.print_help(sys.stderr)
        return ExitCode.USAGE_ERROR
    with _plain_terminal(), _stopped_by_signals() as received:
        code = _run(args)
        if received and code not in (ExitCode.HANGUP, ExitCode.TERMINATED):
            # the signal's exception landed where Python could not raise it (a finaliser)
            stopped = Terminated(received[0])
            say(f"sphkit: stopped by {stopped.name}", sys.stderr)
            return stopped.exit_code
        return code


def _run(args: argparse.Namespace) -> int:
    try:
        return int(args._run(args))
    except ConfigError as exc:
        _report_problems(exc, sys.stderr)
        return exc.exit_code
    except SphkitError as exc:
        say(f"sphkit: error: {exc}", sys.stderr)
        return exc.exit_code
    except Terminated as exc:
        say(f"sphkit: stopped by {exc.name}", sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        say("sphkit: interrupted", sys.stderr)
        return ExitCode.INTERRUPTED
    except BrokenPipeError:  # e.g. `sphkit plugins list | head`
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return ExitCode.OK
    except OSError as exc:  # a path or the machine refused: never a bug of sphkit's (exit 3)
        fault = OutputError(f"{exc.strerror or exc}" + (f": {exc.filename}" if exc.filename else ""), exc.errno)
        say(f"sphkit: error: {fault}", sys.stderr)
        return fault.exit_code
    except Exception as exc:  # noqa: BLE001 - the last line of defence
        if os.environ.get(DEBUG_ENV) == "1":
            traceback.print_exc(file=sys.stderr)
        hint = "" if os.environ.get(DEBUG_ENV) == "1" else f" Set {DEBUG_ENV}=1 to see the traceback."
        say(
            f"sphkit: internal error: {type(exc).__name__}: {exc}\n"
            "This is a bug in sphkit or in one of its plugins, not a problem with your input; "
            f"please report it with the command you ran.{hint}",
            sys.stderr,
        )
        return ExitCode.INTERNAL_ERROR


def say(text: str, stream: TextIO | None = None) -> None:
    """Print a line for the user: control characters from a file or a plugin escaped (shown,
    never obeyed by the terminal), and nothing raised when the terminal has gone (a hang-up)."""
    stream = sys.stdout if stream is None else stream
    try:
        print(printable(str(text), keep="\n\t"), file=stream, flush=True)
    except OSError:  # EIO from a terminal that hung up: there is nobody left to tell
        pass


#: What a character the terminal's encoding lacks becomes (anything else: ``?``).
_ASCII = {"\u2014": "-", "\u2013": "-", "\u00b7": "|", "\u2026": "...", "\u2588": "#", "\u2591": ".",
          "\u00d7": "x", "\u2192": "->", "\u2264": "<=", "\u2265": ">=", "\u2248": "~", "\u00b2": "^2",
          "\u00b3": "^3", "\u03c1": "rho", "\u0394": "d", "\u00b1": "+-", "\u2018": "'", "\u2019": "'",
          "\u201c": '"', "\u201d": '"'}
_ERRORS = "sphkit-plain"


def _plain_text(error: UnicodeError) -> tuple[str, int]:
    if not isinstance(error, UnicodeEncodeError):
        raise error
    text = "".join(_ASCII.get(ch, "?") for ch in error.object[error.start : error.end])
    return text, error.end


@contextmanager
def _plain_terminal() -> Iterator[None]:
    """On a terminal (or pipe) whose encoding cannot show every character sphkit writes (an
    ASCII locale: ``LC_ALL=C``), the rest is written in plain letters (``—`` as ``-``, the
    bars' blocks as ``#``), never an error."""
    codecs.register_error(_ERRORS, _plain_text)
    changed = []
    for stream in (sys.stdout, sys.stderr):
        reconfigure = getattr(stream, "reconfigure", None)
        encoding = getattr(stream, "encoding", None) or "utf-8"
        try:
            "\u2014\u2588".encode(encoding)
            continue
        except (UnicodeEncodeError, LookupError):
            pass
        if reconfigure is not None:
            changed.append((stream, stream.errors))
            reconfigure(errors=_ERRORS)
    try:
        yield
    finally:
        for stream, errors in changed:
            try:
                getattr(stream, "reconfigure")(errors=errors)
            except (ValueError, OSError):
                pass


@contextmanager
def _stopped_by_signals() -> Iterator[list[int]]:
    """SIGTERM and SIGHUP end any command as an exception (a message and the signal's exit
    code, after the clean-ups of an interrupt), not silently; ``study run`` handles them
    itself while its cases run (:func:`~sphkit.run.scheduler.graceful_interrupts`). The
    signals received are listed in what it yields: one whose exception landed in a
    finaliser (where Python prints and drops it; not printed here) still decides the exit
    code."""
    received: list[int] = []
    if threading.current_thread() is not threading.main_thread():
        yield received
        return

    def stop(signum: int, frame: object) -> None:
        received.append(int(signum))
        raise Terminated(signum)

    def unraisable(info: sys.UnraisableHookArgs) -> None:
        if not issubclass(info.exc_type, Terminated):
            previous_hook(info)

    previous = {signum: signal.signal(signum, stop) for signum in (signal.SIGTERM, signal.SIGHUP)}
    previous_hook, sys.unraisablehook = sys.unraisablehook, unraisable
    try:
        yield received
    finally:
        for signum, action in previous.items():
            signal.signal(signum, signal.SIG_DFL if action is None else action)
        if sys.unraisablehook is unraisable:
            sys.unraisablehook = previous_hook


def _report_problems(exc: ConfigError, stream: TextIO) -> None:
    for problem in exc.problems:
        say(problem.format(), stream)
    n = len(exc.problems)
    files = {p.file for p in exc.problems if p.file}
    where = f" in {files.pop()}" if len(files) == 1 else ""
    say(f"{n} problem{'s' if n != 1 else ''} found{where}", stream)


if __name__ == "__main__":
    sys.exit(main())
