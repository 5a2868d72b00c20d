"""The error types of sphkit and the exit codes of its command line.

The library raises only :class:`SphkitError` and its subclasses for problems a
user can fix; the command line turns them into a message and an exit code,
never a traceback.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import IntEnum


class ExitCode(IntEnum):
    """Exit codes of the ``sphkit`` command."""

    OK = 0
    #: The command ran, but some of its work failed: a case failed (an exception, an I/O
    #: error) or was stopped at a limit, or the study stopped on a fault (a full disk, a lost
    #: executor); or the machine refused to write (a full disk, a read-only file system, no
    #: permission). An unstable case is an outcome, not a failure, unless ``--strict``.
    CASES_FAILED = 1
    #: The input was wrong: a study file, a component name, a parameter.
    USAGE_ERROR = 2
    #: A bug in sphkit or a plugin; the message says where to report it.
    INTERNAL_ERROR = 3
    #: Interrupted by the user (SIGINT, Ctrl-C).
    INTERRUPTED = 130
    #: Stopped by SIGHUP (the terminal went away): 128 + 1, as the shell reports it.
    HANGUP = 129
    #: Stopped by SIGTERM (``timeout``, a CI runner, ``kill``): 128 + 15.
    TERMINATED = 143

    @classmethod
    def for_signal(cls, signum: int) -> ExitCode:
        """The exit code of a command a signal stopped: ``128 + signum``, as a shell gives it."""
        return {2: cls.INTERRUPTED, 1: cls.HANGUP, 15: cls.TERMINATED}.get(int(signum), cls.INTERRUPTED)


class SphkitError(Exception):
    """Base of every error a user can act on."""

    exit_code: ExitCode = ExitCode.USAGE_ERROR


class Terminated(KeyboardInterrupt):
    """SIGTERM or SIGHUP arrived: what is running stops now, as after a second Ctrl-C (a
    :class:`KeyboardInterrupt`, so that every clean-up of an interrupt runs), and the
    command ends with the signal's exit code."""

    def __init__(self, signum: int) -> None:
        super().__init__(signum)
        self.signum = int(signum)

    @property
    def name(self) -> str:
        return {1: "SIGHUP", 15: "SIGTERM"}.get(self.signum, f"signal {self.signum}")

    @property
    def exit_code(self) -> ExitCode:
        return ExitCode.for_signal(self.signum)


@dataclass(frozen=True)
class Problem:
    """One problem found in an input, with where it is and what would be valid.

    Parameters
    ----------
    message
        What is wrong, in words.
    path
        Key path inside the document, e.g. ``("variants", "corrected", "viscosity", "mu")``.
    file
        The file the document came from, if any.
    line
        1-based line number of the offending key or value, if known.
    expected
        What would have been valid.
    found
        What was found instead (already formatted).
    """

    message: str
    path: tuple[str | int, ...] = ()
    file: str | None = None
    line: int | None = None
    expected: str | None = None
    found: str | None = None

    @property
    def dotted_path(self) -> str:
        return format_path(self.path)

    def format(self) -> str:
        where = self.file or "<input>"
        if self.line is not None:
            where += f":{self.line}"
        head = f"{where}: {self.dotted_path}: " if self.path else f"{where}: "
        text = head + self.message
        if self.expected is not None:
            text += f"\n    expected: {self.expected}"
        if self.found is not None:
            text += f"\n    found:    {self.found}"
        return text


def format_path(path: tuple[str | int, ...]) -> str:
    """Render a key path as ``a.b[2].c`` (a key with a control character in it escaped, see
    :func:`printable`)."""
    out = ""
    for part in path:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += ("." if out else "") + printable(str(part))
    return out or "<root>"


_ESCAPES = {"\n": "\\n", "\t": "\\t", "\r": "\\r", "\x1b": "\\e", "\0": "\\0"}


def printable(text: str, *, quoted: bool = False, keep: str = "") -> str:
    """``text`` with every character a terminal would act on (ESC, the other control
    characters, bidirectional overrides) written as a YAML escape (``\\e``, ``\\n``,
    ``\\x7f``, ``\\u202e``), so that a name or value from a file is shown, never obeyed.
    ``quoted``: for the inside of a double-quoted YAML string (backslash and ``"`` escaped
    too); ``keep``: characters left as they are (a message's own line breaks)."""
    out = []
    for ch in text:
        if (ch.isprintable() or ch in keep) and not (quoted and ch in '\\"'):
            out.append(ch)
        elif ch in _ESCAPES:
            out.append(_ESCAPES[ch])
        elif quoted and ch in '\\"':
            out.append("\\" + ch)
        elif ord(ch) < 0x100:
            out.append(f"\\x{ord(ch):02x}")
        elif ord(ch) < 0x10000:
            out.append(f"\\u{ord(ch):04x}")
        else:
            out.append(f"\\U{ord(ch):08x}")
    return "".join(out)


@dataclass
class ConfigError(SphkitError):
    """One or more problems in a study file or a component configuration."""

    problems: list[Problem] = field(default_factory=list)

    def __post_init__(self) -> None:
        super().__init__(self.__str__())

    def __str__(self) -> str:
        n = len(self.problems)
        head = f"{n} problem{'s' if n != 1 else ''} found"
        return head + ":\n" + "\n".join(p.format() for p in self.problems)


class RegistryError(SphkitError):
    """A component could not be registered or found."""


class UnknownComponentError(RegistryError):
    """A component name that no installed plugin provides."""

    def __init__(self, category: str, name: str, available: list[str], suggestion: str | None):
        self.category = category
        self.name = name
        self.available = available
        self.suggestion = suggestion
        text = f"unknown {category} {name!r}"
        if suggestion:
            text += f"; did you mean {suggestion!r}?"
        text += f" Available {category} components: {', '.join(available) or '(none)'}."
        text += " Install a plugin that provides it, or run `sphkit plugins list`."
        super().__init__(text)


class DuplicateComponentError(RegistryError):
    """Two providers registered the same component name in one category."""


class NumericalError(SphkitError):
    """A run met a numerical condition it cannot continue from (e.g. NaN)."""

    exit_code = ExitCode.CASES_FAILED
