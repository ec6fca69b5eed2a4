"""missionc from Python: check, compile, plan, simulate and verify missions.

Each function runs the missionc command of the same name in this process
(the Rust extension ``missionc._native``), so it checks, plans and proves
exactly what the command line does, and returns the command's JSON output
(docs/INTERFACES.md in the repository) as Python dicts and lists.

A mission is given as a path (a ``pathlib.Path``, or a one-line ``str``
naming an existing file or ending in ``.mission``) or as its text (any other
``str``). Maps named by a mission
text are read relative to the working directory; by a mission file,
relative to that file.

Errors in the mission raise :class:`MissionError`, whose ``diagnostics`` are
:class:`Diagnostic` objects; an argument the command line would refuse
raises ``ValueError``.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from typing import Any, List, Optional, Sequence, Tuple, Union

from . import _native

__all__ = [
    "Diagnostic",
    "MissionError",
    "check",
    "compile",
    "plan",
    "simulate",
    "verify",
    "learn",
    "run",
    "__version__",
]

__version__ = _native.version()

Mission = Union[str, "os.PathLike[str]"]

#: Exit codes of the command line (docs/INTERFACES.md).
EXIT_OK, EXIT_INPUT, EXIT_USAGE = 0, 1, 2
# `missionc verify`: a counterexample (3); no counterexample, but a check
# that is not decided (4).
EXIT_COUNTEREXAMPLE, EXIT_UNKNOWN = 3, 4


@dataclass(frozen=True)
class Diagnostic:
    """One diagnostic, as ``--message-format json`` gives it: 1-based
    ``line``/``column`` of its start and end, and ``rendered``, the report a
    person reads."""

    severity: str
    code: str
    message: str
    file: Optional[str] = None
    line: Optional[int] = None
    column: Optional[int] = None
    end_line: Optional[int] = None
    end_column: Optional[int] = None
    help: Optional[str] = None
    labels: List[dict] = field(default_factory=list)
    rendered: str = ""

    @property
    def is_error(self) -> bool:
        return self.severity == "error"

    @classmethod
    def from_json(cls, d: dict) -> "Diagnostic":
        span = d.get("span") or {}
        return cls(
            severity=d.get("severity", "error"),
            code=d.get("code", ""),
            message=d.get("message", ""),
            file=d.get("file"),
            line=span.get("line"),
            column=span.get("column"),
            end_line=span.get("end_line"),
            end_column=span.get("end_column"),
            help=d.get("help"),
            labels=list(d.get("labels") or []),
            rendered=d.get("rendered", ""),
        )

    def __str__(self) -> str:
        return self.rendered.rstrip() or f"{self.severity}[{self.code}]: {self.message}"


class MissionError(Exception):
    """The mission (or the command on it) failed: ``diagnostics`` say why,
    ``exit_code`` is the command line's, and ``output`` is what the command
    still produced (for example the JSON of a plan with an infeasible
    agent, or of a run whose task was not done), parsed when it is JSON."""

    def __init__(self, message: str, diagnostics: Sequence[Diagnostic], exit_code: int, output: Any = None):
        super().__init__(message)
        self.diagnostics = list(diagnostics)
        self.exit_code = exit_code
        self.output = output

    def __str__(self) -> str:
        head = self.args[0] if self.args else "mission error"
        return "\n".join([head] + [str(d) for d in self.diagnostics])


def _source(mission: Mission) -> Tuple[str, Optional[str]]:
    """The file argument and the standard input for ``mission``."""
    if isinstance(mission, os.PathLike):
        return os.fspath(mission), None
    if not isinstance(mission, str):
        raise TypeError(f"a mission is a path or its text, not {type(mission).__name__}")
    one_line = "\n" not in mission and mission.strip()
    if one_line and (os.path.exists(mission) or mission.endswith(".mission")):
        # A path: an existing one (a directory for check), or a name that
        # only a missing file would have (its error says it is missing).
        return mission, None
    return "-", mission


def _flags(**options: Any) -> List[str]:
    """Command-line flags: `name_x=v` is `--name-x=v`, `True` a bare flag,
    `None` and `False` none."""
    out = []
    for name, value in options.items():
        flag = "--" + name.replace("_", "-")
        if value is True:
            out.append(flag)
        elif value is not None and value is not False:
            out.append(f"{flag}={value}")
    return out


def _float(x: Optional[float]) -> Optional[str]:
    return None if x is None else repr(float(x))


def run(args: Sequence[str], stdin: Optional[str] = None) -> Tuple[int, str, str]:
    """Runs ``missionc ARGS...`` in process: ``(exit_code, stdout, stderr)``."""
    return _native.run([str(a) for a in args], stdin)


def _diagnostics(stderr: str) -> Tuple[List[Diagnostic], List[str]]:
    """The JSON diagnostics on ``stderr`` and its other lines."""
    diags, other = [], []
    for line in stderr.splitlines():
        try:
            d = json.loads(line)
        except ValueError:
            if line.strip():
                other.append(line)
            continue
        if isinstance(d, dict) and "summary" not in d:
            diags.append(Diagnostic.from_json(d))
    return diags, other


def _command(
    name: str,
    mission: Mission,
    flags: Sequence[str],
    parse: bool = True,
    fail: bool = True,
    accept: Sequence[int] = (),
) -> Tuple[Any, List[Diagnostic]]:
    """Runs command `name` on `mission`: its output (parsed when JSON) and
    diagnostics. A usage error raises ValueError; another failing exit code
    raises MissionError unless `fail` is false or the code is in `accept`."""
    file, stdin = _source(mission)
    # Flags first, each `--flag=value`, then `--` and the file: a value or a
    # file name that starts with `-` is never read as a flag.
    code, out, err = run([name, *flags, "--message-format=json", "--", file], stdin)
    diags, other = _diagnostics(err)
    if code == EXIT_USAGE and not diags:
        raise ValueError(err.strip())
    value: Any = out
    if parse and out.strip():
        try:
            value = json.loads(out)
        except ValueError:
            value = out
    if code != EXIT_OK and code not in accept:
        errors = [d for d in diags if d.is_error]
        first = (errors or diags)[0].message if diags else (other[0] if other else f"exit code {code}")
        if code == EXIT_USAGE:
            raise ValueError(first)
        if fail:
            raise MissionError(f"missionc {name}: {first}", diags, code, value)
    return value, diags


def check(mission: Mission) -> List[Diagnostic]:
    """The diagnostics of a mission (errors and warnings); an empty list
    when it is clean. Never raises for errors in the mission."""
    _, diags = _command("check", mission, [], parse=False, fail=False)
    return diags


def compile(
    mission: Mission,
    emit: str = "tahd",
    agent: Optional[str] = None,
    format: str = "json",
) -> Any:
    """What ``missionc compile --emit EMIT`` writes: ``ast``, ``mitl``,
    ``wts``, ``tahd`` or ``product``; as a dict for ``format="json"``, as
    text for ``text``, ``dot`` and ``uppaal``."""
    flags = _flags(emit=emit, format=format, agent=agent)
    value, _ = _command("compile", mission, flags, parse=format == "json")
    return value


def plan(
    mission: Mission,
    agent: Optional[str] = None,
    h: Optional[float] = None,
    search: str = "exact",
    max_memory_mib: Optional[int] = None,
) -> dict:
    """Each agent's least-violating plan (``missionc plan --format json``):
    ``{"mission", "agents": [{"agent", "h", "feasible", "run", "dc", "dd",
    "dh", "stats"}, ...]}``. An infeasible agent raises MissionError, with
    the whole answer in its ``output``."""
    memory = None if max_memory_mib is None else int(max_memory_mib)
    flags = _flags(format="json", search=search, agent=agent, h=_float(h), max_memory=memory)
    value, _ = _command("plan", mission, flags)
    return value


def simulate(mission: Mission) -> dict:
    """The embedded multi-agent run (``missionc simulate --format json``):
    the trace, per agent its samples as lists (``t``, ``x``, ``u_r``, ...),
    ready for ``numpy.asarray``. A run whose task is not done raises
    MissionError with the trace in its ``output``."""
    value, _ = _command("simulate", mission, ["--format=json"])
    return value


def verify(
    mission: Mission,
    agent: Optional[str] = None,
    all: bool = False,
    with_shield: bool = False,
    strict: bool = False,
    dt: Optional[float] = None,
    timeout_ms: Optional[int] = None,
    budget_ms: Optional[int] = None,
    no_search: bool = False,
) -> dict:
    """The proof that no bounded human input breaks the hard part
    (``missionc verify --format json``). The report's ``exit`` is the
    command's exit code: 0 when every check is proved, 4 when none is a
    counterexample but some are ``unknown``. A counterexample (exit code 3)
    raises MissionError, with the report in its ``output``; so does an
    ``unknown`` (exit code 4) when ``strict`` is true."""
    flags = _flags(
        format="json",
        agent=agent,
        all=all,
        with_shield=with_shield,
        no_search=no_search,
        dt=_float(dt),
        timeout_ms=None if timeout_ms is None else int(timeout_ms),
        budget_ms=None if budget_ms is None else int(budget_ms),
    )
    accept = () if strict else (EXIT_UNKNOWN,)
    value, _ = _command("verify", mission, flags, accept=accept)
    return value


def learn(mission: Mission, agent: str, followed: Sequence[str], learner: str = "exact") -> dict:
    """The preference ``h`` learned from a followed run of regions
    (``missionc learn --format json``)."""
    flags = [f"--agent={agent}", "--followed=" + ",".join(followed), f"--learner={learner}", "--format=json"]
    value, _ = _command("learn", mission, flags)
    return value
