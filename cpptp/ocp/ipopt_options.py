"""IPOPT's own option registry, read once, and the check of raw IPOPT options against it.

``SolverOptions(ipopt=...)`` and ``mpc.Ipopt(ipopt=...)`` pass options to IPOPT
unread.  A misspelt name, a value of the wrong type or out of range, or a
string IPOPT does not know would surface as CasADi's ``RuntimeError`` when the
solver object is built ("type mismatch", "Invalid options were detected by
Ipopt", with IPOPT's explanation on stdout), or on other builds as a solve
that ends in ``Invalid_Option``.  :func:`check_ipopt_options` decides each of
them when the options are made, from the registry IPOPT itself prints
(``print_options_documentation``, doxygen mode: every option's type, range and
allowed strings) for a one-variable problem: about 40 ms, once per process.
"""

from __future__ import annotations

import difflib
import functools
import math
import numbers
import os
import re
import tempfile
from dataclasses import dataclass
from typing import Any, cast

from ..errors import CpptpValueError
from ..validation import ErrorType, describe

__all__ = ["IpoptOption", "ipopt_registry", "ipopt_option_refusal", "check_ipopt_options"]


@dataclass(frozen=True)
class IpoptOption:
    """One registered IPOPT option: its type and what values it takes."""

    name: str
    #: ``"real"``, ``"integer"`` or ``"string"``.
    kind: str
    lower: float = -math.inf
    lower_strict: bool = False
    upper: float = math.inf
    upper_strict: bool = False
    #: The strings a string option takes (lower case); None: any string (a file name).
    values: tuple[str, ...] | None = None

    def allowed(self) -> str:
        """What the option takes, for a message: ``'a real number with 0 < tol'``, ``"one of ['yes', 'no']"``."""
        if self.kind == "string":
            return "any string" if self.values is None else f"one of {list(self.values)}"
        what = "a real number" if self.kind == "real" else "an integer"
        lo = "" if self.lower == -math.inf else f"{self.lower:g} {'<' if self.lower_strict else '<='} "
        hi = "" if self.upper == math.inf else f" {'<' if self.upper_strict else '<='} {self.upper:g}"
        return what if not (lo or hi) else f"{what} with {lo}{self.name}{hi}"

    def refusal(self, value: object) -> str | None:
        """Why ``value`` is refused (None: accepted)."""
        if self.kind == "string":
            if not isinstance(value, str):
                return f"must be a string ({self.allowed()})"
            if self.values is not None and value.lower() not in self.values:
                return f"is not {self.allowed()}"
            return None
        if self.kind == "integer":
            ok = isinstance(value, numbers.Integral) and not isinstance(value, bool)
        else:
            ok = (isinstance(value, numbers.Real) and not isinstance(value, bool)
                  and not math.isnan(float(value)))
        if not ok:
            return f"must be {self.allowed()}"
        x = float(value)   # type: ignore[arg-type]
        inside = ((x > self.lower if self.lower_strict else x >= self.lower)
                  and (x < self.upper if self.upper_strict else x <= self.upper))
        return None if inside else f"must be {self.allowed()}"


_ENTRY = re.compile(r"\\anchor OPT_(\w+)\n<strong>\1</strong>.*?</blockquote>", re.S)
_RANGE = re.compile(r"The valid range for this (real|integer) option is (.*?) and its default value")
_BOUND = re.compile(r"^(?:(\S+) (<|&le;|&lt;) )?(\w+)(?: (<|&le;|&lt;) (\S+))?$")
_STRING = re.compile(r"The default value for this string option is")
_POWER = re.compile(r"10<sup>([+-]?\d+)</sup>")


def _number(text: str) -> float:
    return float(_POWER.sub(r"1e\1", text))


def _parse(entry: str, name: str) -> IpoptOption | None:
    """The option that one doxygen entry of IPOPT's documentation describes (None: not understood)."""
    kind = _RANGE.search(entry)
    if kind is not None:
        bounds = kind.group(2).strip()
        if bounds == "unrestricted":
            return IpoptOption(name, kind.group(1))
        m = _BOUND.match(bounds)
        if m is None or m.group(3) != name:
            return None
        lo, lo_op, _, hi_op, hi = m.groups()
        return IpoptOption(name, kind.group(1),
                           lower=-math.inf if lo is None else _number(lo), lower_strict=lo_op == "<",
                           upper=math.inf if hi is None else _number(hi), upper_strict=hi_op in ("<", "&lt;"))
    if _STRING.search(entry) is None:
        return None
    listed = entry.split("Possible values:", 1)[1] if "Possible values:" in entry else ""
    inline = listed.strip().split("\n", 1)[0].strip()
    if inline and not inline.startswith("-"):               # "Possible values: yes, no"
        values = [v.strip() for v in inline.split(",")]
    else:                                                   # " - mumps: use the MUMPS package"
        values = [line.strip()[2:].split(":", 1)[0].strip() for line in listed.splitlines()
                  if line.strip().startswith("- ")]
    if not values or "*" in values:
        return IpoptOption(name, "string")
    return IpoptOption(name, "string", values=tuple(v.lower() for v in values))


#: Options IPOPT registers but leaves out of its documentation, as its own error message describes them.
_UNDOCUMENTED = {"sb": IpoptOption("sb", "string", values=("yes", "no"))}


@functools.lru_cache(maxsize=1)
def ipopt_registry() -> dict[str, IpoptOption] | None:
    """Every option of the IPOPT that CasADi loads, by name; None where its documentation cannot be read.

    IPOPT writes the documentation of all its options (advanced ones too)
    into a file it is given, when a solver object is built for a problem of
    one variable; the file lies in a temporary folder removed afterwards.
    """
    import casadi as ca

    x = ca.SX.sym("x")
    with tempfile.TemporaryDirectory(prefix="cpptp-ipopt-") as folder:
        path = os.path.join(folder, "options.txt")
        try:
            solver = ca.nlpsol("cpptp_ipopt_registry", "ipopt", {"x": x, "f": x ** 2}, {
                "print_time": False, "ipopt.print_level": 0, "ipopt.sb": "yes", "ipopt.output_file": path,
                "ipopt.file_print_level": 5, "ipopt.print_options_documentation": "yes",
                "ipopt.print_advanced_options": "yes", "ipopt.print_options_mode": "doxygen"})
            del solver              # IPOPT flushes and closes its file when the solver object goes
            with open(path, encoding="utf-8", errors="replace") as f:
                text = f.read()
        except (RuntimeError, OSError):
            return None
    registry = {}
    for m in _ENTRY.finditer(text):
        option = _parse(m.group(0), m.group(1))
        if option is not None:
            registry[option.name] = option
    # a documentation this parser does not understand is no registry (rather no check than false refusals)
    if not {"tol", "max_iter", "mu_strategy", "linear_solver"} <= set(registry):
        return None
    return {**_UNDOCUMENTED, **registry}


_UNKNOWN = "is no IPOPT option"


def _undocumented_refusal(name: str, value: object) -> str | None:
    """Why IPOPT refuses an option its documentation leaves out (``sb``), :data:`_UNKNOWN` for no such option.

    Decided by building a solver object of one variable with that option alone
    (a few ms; such names are rare).
    """
    import casadi as ca

    x = ca.SX.sym("x")
    try:
        ca.nlpsol("cpptp_ipopt_probe", "ipopt", {"x": x, "f": x ** 2},
                  {"print_time": False, "ipopt.print_level": 0, "ipopt.sb": "yes", "ipopt." + name: cast(Any, value)})
    except (RuntimeError, NotImplementedError, TypeError) as exc:
        if "No such IPOPT option" in str(exc):
            return _UNKNOWN
        return "is refused by IPOPT (an option it does not document)"
    return None


def ipopt_option_refusal(key: str, value: object) -> str | None:
    """Why IPOPT would refuse ``key = value`` (``key`` bare or ``"ipopt."``-prefixed); None if it takes it.

    None too where IPOPT's registry cannot be read (nothing is decided then).
    """
    registry = ipopt_registry()
    if registry is None:
        return None
    bare = key.removeprefix("ipopt.")
    option = registry.get(bare)
    why = _undocumented_refusal(bare, value) if option is None else option.refusal(value)
    if why == _UNKNOWN:
        close = difflib.get_close_matches(bare, registry, n=3)
        hint = f"; did you mean {' or '.join(repr(c) for c in close)}?" if close else ""
        return f"is refused: IPOPT has no option {bare!r}{hint}"
    return None if why is None else f"{why} (IPOPT's option {bare!r})"


def check_ipopt_options(name: str, options: object, error: ErrorType = CpptpValueError) -> dict[str, Any]:
    """``options`` (a dict of raw IPOPT options, bare or ``"ipopt."``-prefixed) if IPOPT takes every one.

    Raises ``error`` naming ``name[key]``, the value and what IPOPT allows
    (:func:`ipopt_option_refusal`): a name it does not know (with the closest
    names it knows), a value of the wrong type, out of its range, or a string
    not among its settings.  Where IPOPT's registry cannot be read, only the
    dict and its keys are checked.
    """
    if not isinstance(options, dict) or not all(isinstance(k, str) for k in options):
        raise error(f"{name} = {describe(options)} must be a dict with str keys (IPOPT option names)")
    for key, value in options.items():
        why = ipopt_option_refusal(key, value)
        if why is not None:
            raise error(f"{name}[{key!r}] = {describe(value)} {why}")
    return options
