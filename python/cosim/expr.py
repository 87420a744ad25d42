"""Expressions of time `t` in the scenario files (evalexpr syntax), evaluated in Python.

The harness evaluates these strings with the Rust crate evalexpr (cosim/src/expr.rs).
This module is an independent reader of the subset scenarios need, without `eval`: a
small tokenizer and parser, evaluated in floating point (IEEE doubles, libm):

- numbers: `2`, `2.0`, `.5`, `1e-3` (all read as floats);
- names: `t` (s), `pi`, `math::pi`, `e`, `math::e`, and the paper's delay profiles in
  seconds `tau1 = 0.010 + 0.005*sin(pi*t)`, `tau2 = 0.020 + 0.005*cos(0.5*pi*t)`,
  `tau3 = 0.030 + 0.005*cos(pi*t)*sin(0.5*pi*t)`;
- operators, loosest first, all left-associative: `||`, `&&`, `== != < <= > >=`,
  `+ -`, `* / %`, unary `-` and `!`, `^` (power, so `-a^2` is `-(a^2)` and `a^b^c`
  is `(a^b)^c`), parentheses;
- functions, with their arguments in parentheses: `math::sin cos tan asin acos atan
  atan2 sinh cosh tanh asinh acosh atanh exp exp2 ln log log2 log10 pow sqrt cbrt abs`,
  `floor`, `ceil`, `round`, `min`, `max`, `if(cond, a, b)`.

Where evalexpr's integer rules would give another value than floating point, the
expression is refused when parsed, naming the rewrite, rather than evaluated differently:
`/` or `%` between two integer-valued operands (`1/2` is 0 in evalexpr: write `1.0/2`),
`==`/`!=` between an integer and a float (evalexpr compares the type too), and integer
literals beyond 2^53 (not exact as a float). An integer overflow inside integer-only
arithmetic below that (evalexpr: an error) is not detected, nor `min`/`max` beyond 2^63
or of NaNs only (evalexpr starts from the i64 bounds). Everything else (strings,
`true`/`false`, assignments, `;`, `random`, a function without parentheses, `a^-b`:
write `a^(-b)`) is refused with a message naming the text.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import math
import re

PI = math.pi
E = math.e
EXACT_INT_MAX = 2**53


def tau1(t: float) -> float:
    return 0.010 + 0.005 * math.sin(PI * t)


def tau2(t: float) -> float:
    return 0.020 + 0.005 * math.cos(0.5 * PI * t)


def tau3(t: float) -> float:
    return 0.030 + 0.005 * math.cos(PI * t) * math.sin(0.5 * PI * t)


NAMES = ("t", "pi", "math::pi", "e", "math::e", "tau1", "tau2", "tau3")


class ExprError(ValueError):
    """An expression that cannot be read or evaluated."""


# The C library's functions, for the arguments where Python's math module raises
# instead of returning the IEEE result (Rust's f64 methods call the same libm).
_LIBM = ctypes.CDLL(ctypes.util.find_library("m") or "libm.so.6")


def _c(name: str, nargs: int):
    f = getattr(_LIBM, name)
    f.restype = ctypes.c_double
    f.argtypes = [ctypes.c_double] * nargs
    return f


def _libm1(name: str):
    py = getattr(math, name)
    c = _c(name, 1)

    def f(x: float) -> float:
        try:
            return py(x)
        except (ValueError, OverflowError):
            return c(x)

    return f


def _libm2(name: str, pyname: str | None = None):
    py = getattr(math, pyname or name)
    c = _c(name, 2)

    def f(x: float, y: float) -> float:
        try:
            return py(x, y)
        except (ValueError, OverflowError):
            return c(x, y)

    return f


_ln = _libm1("log")


def _floor(x: float) -> float:
    return float(math.floor(x)) if math.isfinite(x) else x


def _ceil(x: float) -> float:
    return float(math.ceil(x)) if math.isfinite(x) else x


def _round(x: float) -> float:
    # Rust's f64::round: half away from zero (Python's round() is half to even).
    if not math.isfinite(x):
        return x
    a = abs(x)
    f = math.floor(a)
    r = f + 1.0 if a - f >= 0.5 else float(f)
    return math.copysign(r, x)


# name -> (number of arguments, function of floats).
_FLOAT_FUNCTIONS = {
    "math::ln": (1, _ln),
    "math::log": (2, lambda a, b: _ln(a) / _ln(b)),
    "math::log2": (1, _libm1("log2")),
    "math::log10": (1, _libm1("log10")),
    "math::exp": (1, _libm1("exp")),
    "math::exp2": (1, _libm1("exp2")),
    "math::pow": (2, _libm2("pow")),
    "math::cos": (1, _libm1("cos")),
    "math::acos": (1, _libm1("acos")),
    "math::cosh": (1, _libm1("cosh")),
    "math::acosh": (1, _libm1("acosh")),
    "math::sin": (1, _libm1("sin")),
    "math::asin": (1, _libm1("asin")),
    "math::sinh": (1, _libm1("sinh")),
    "math::asinh": (1, _libm1("asinh")),
    "math::tan": (1, _libm1("tan")),
    "math::atan": (1, _libm1("atan")),
    "math::tanh": (1, _libm1("tanh")),
    "math::atanh": (1, _libm1("atanh")),
    "math::atan2": (2, _libm2("atan2")),
    "math::sqrt": (1, _libm1("sqrt")),
    "math::cbrt": (1, _libm1("cbrt")),
    "math::abs": (1, abs),
    "floor": (1, _floor),
    "ceil": (1, _ceil),
    "round": (1, _round),
}
_OTHER_FUNCTIONS = ("min", "max", "if")
FUNCTIONS = tuple(_FLOAT_FUNCTIONS) + _OTHER_FUNCTIONS

_pow = _libm2("pow")

_TOKEN = re.compile(
    r"""\s*(?:
      (?P<num>(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)(?![A-Za-z_:.\d])
    | (?P<name>[A-Za-z_][A-Za-z0-9_]*(?:::[A-Za-z_][A-Za-z0-9_]*)*)
    | (?P<op>&&|\|\||==|!=|<=|>=|[-+*/%^()<>!,])
    )""",
    re.VERBOSE,
)


def _tokenize(text: str) -> list[tuple[str, str, int]]:
    out = []
    pos = 0
    n = len(text)
    while pos < n:
        if text[pos:].strip() == "":
            break
        m = _TOKEN.match(text, pos)
        if m is None:
            start = pos + (len(text[pos:]) - len(text[pos:].lstrip()))
            raise ExprError(
                f'expression "{text}": cannot read "{text[start:start + 10]}" at '
                f"character {start + 1} (allowed: numbers, names, + - * / % ^, "
                "comparisons, && || !, parentheses, function calls)"
            )
        kind = m.lastgroup
        out.append((kind, m.group(kind), m.start(kind)))
        pos = m.end()
    return out


def _nearest(name: str, candidates, n: int = 3) -> list[str]:
    import difflib

    return difflib.get_close_matches(name, candidates, n=n, cutoff=0.0)


class _Parser:
    def __init__(self, text: str):
        self.text = text
        self.toks = _tokenize(text)
        self.i = 0

    def error(self, msg: str) -> ExprError:
        return ExprError(f'cannot parse expression "{self.text}": {msg}')

    def peek(self):
        return self.toks[self.i] if self.i < len(self.toks) else (None, None, len(self.text))

    def take(self):
        t = self.peek()
        self.i += 1
        return t

    def expect(self, value: str):
        kind, v, pos = self.take()
        if v != value or kind != "op":
            found = "the end" if kind is None else f'"{v}" at character {pos + 1}'
            raise self.error(f'expected "{value}", found {found}')

    def parse(self):
        if not self.toks:
            raise self.error("it is empty")
        node = self.binary(0)
        kind, v, pos = self.peek()
        if kind is not None:
            raise self.error(f'unexpected "{v}" at character {pos + 1}')
        return node

    # Binary levels, loosest first (evalexpr precedences 70, 75, 80, 95, 100).
    LEVELS = (("||",), ("&&",), ("==", "!=", "<", "<=", ">", ">="), ("+", "-"), ("*", "/", "%"))

    def binary(self, level: int):
        if level == len(self.LEVELS):
            return self.unary()
        node = self.binary(level + 1)
        while True:
            kind, v, _ = self.peek()
            if kind == "op" and v in self.LEVELS[level]:
                self.take()
                node = ("bin", v, node, self.binary(level + 1))
            else:
                return node

    def unary(self):
        kind, v, _ = self.peek()
        if kind == "op" and v in ("-", "!"):
            self.take()
            return ("neg" if v == "-" else "not", self.unary())
        return self.power()

    def power(self):
        node = self.primary()
        while True:
            kind, v, pos = self.peek()
            if kind == "op" and v == "^":
                self.take()
                k2, v2, p2 = self.peek()
                if k2 == "op" and v2 in ("-", "!"):
                    raise self.error(
                        f'"^{v2}" at character {p2 + 1}: write the exponent in parentheses, e.g. a^(-b)'
                    )
                node = ("bin", "^", node, self.primary())
            else:
                return node

    def primary(self):
        kind, v, pos = self.take()
        if kind is None:
            raise self.error("it ends where a value is expected")
        if kind == "num":
            if re.fullmatch(r"\d+", v):
                if int(v) > EXACT_INT_MAX:
                    raise self.error(
                        f"the integer {v} at character {pos + 1} is beyond 2^53, not exact as a float "
                        "(and an integer to the Rust evaluator): write it as a float"
                    )
                return ("int", float(v))
            return ("const", float(v))
        if kind == "op" and v == "(":
            node = self.binary(0)
            self.expect(")")
            return node
        if kind == "name":
            k2, v2, _ = self.peek()
            if k2 == "op" and v2 == "(":
                if v not in FUNCTIONS:
                    raise self.error(
                        f"unknown function '{v}' at character {pos + 1} (known: "
                        f"{', '.join(FUNCTIONS)}; nearest: {', '.join(_nearest(v, FUNCTIONS))})"
                    )
                self.take()
                args = [self.binary(0)]
                while self.peek()[1] == "," and self.peek()[0] == "op":
                    self.take()
                    args.append(self.binary(0))
                self.expect(")")
                return ("call", v, args)
            if v in FUNCTIONS:
                raise self.error(f"function '{v}' at character {pos + 1} needs its argument in parentheses")
            if v not in NAMES:
                raise ExprError(
                    f"expression \"{self.text}\" uses unknown name '{v}' (known: t, pi, e, "
                    f"tau1, tau2, tau3; nearest: {', '.join(_nearest(v, NAMES))})"
                )
            return ("name", v)
        raise self.error(f'unexpected "{v}" at character {pos + 1}')


# Static kinds: "int" (evalexpr would compute an integer), "float", "bool".
_KIND_NAMES = {"int": "an integer", "float": "a float", "bool": "a boolean"}


def _kind(node, err) -> str:
    tag = node[0]
    if tag == "int":
        return "int"
    if tag in ("const", "name"):
        return "float"
    if tag == "neg":
        return _number_kind(_kind(node[1], err), '"-"', err)
    if tag == "not":
        if _kind(node[1], err) != "bool":
            raise err('"!" needs a boolean (a comparison)')
        return "bool"
    if tag == "bin":
        op = node[1]
        a, b = _kind(node[2], err), _kind(node[3], err)
        if op in ("&&", "||"):
            if a != "bool" or b != "bool":
                raise err(f'"{op}" needs booleans (comparisons), got {_KIND_NAMES[a]} and {_KIND_NAMES[b]}')
            return "bool"
        if op in ("==", "!="):
            if a != b:
                raise err(
                    f'"{op}" between {_KIND_NAMES[a]} and {_KIND_NAMES[b]}: the Rust evaluator '
                    "compares the type too (1 == 1.0 is false there); write both sides as floats"
                )
            return "bool"
        a, b = _number_kind(a, f'"{op}"', err), _number_kind(b, f'"{op}"', err)
        if op in ("<", "<=", ">", ">="):
            return "bool"
        if op in ("/", "%") and a == b == "int":
            raise err(
                f'"{op}" between two integers: the Rust evaluator divides integers as integers '
                "(1/2 is 0 there); write one of them as a float, e.g. 1.0/2"
            )
        if op == "^":
            return "float"
        return "int" if a == b == "int" else "float"
    name, args = node[1], node[2]
    kinds = [_kind(a, err) for a in args]
    if name == "if":
        if len(args) != 3:
            raise err(f"if takes 3 arguments (condition, then, else), got {len(args)}")
        if kinds[0] != "bool":
            raise err(f"the condition of if must be a boolean (a comparison), got {_KIND_NAMES[kinds[0]]}")
        if "bool" in kinds[1:]:
            raise err("the branches of if must be numbers")
        return "int" if kinds[1] == kinds[2] == "int" else "float"
    for k in kinds:
        _number_kind(k, name, err)
    if name in ("min", "max"):
        if len(args) < 2:
            raise err(f"{name} takes a list of at least 2 numbers, got {len(args)}")
        return "int" if all(k == "int" for k in kinds) else "float"
    n = _FLOAT_FUNCTIONS[name][0]
    if len(args) != n:
        raise err(f"{name} takes {n} argument{'s' if n > 1 else ''}, got {len(args)}")
    return kinds[0] if name == "math::abs" else "float"


def _number_kind(k: str, what: str, err) -> str:
    if k == "bool":
        raise err(f"{what} needs numbers, got a boolean")
    return k


def _fdiv(a: float, b: float) -> float:
    try:
        return a / b
    except ZeroDivisionError:
        if a == 0.0 or math.isnan(a):
            return math.nan
        return math.copysign(math.inf, a) * math.copysign(1.0, b)


def _fmod(a: float, b: float) -> float:
    try:
        return math.fmod(a, b)
    except ValueError:
        return math.nan


_BINARY = {
    "||": lambda a, b: a or b,
    "&&": lambda a, b: a and b,
    "==": lambda a, b: a == b,
    "!=": lambda a, b: a != b,
    "<": lambda a, b: a < b,
    "<=": lambda a, b: a <= b,
    ">": lambda a, b: a > b,
    ">=": lambda a, b: a >= b,
    "+": lambda a, b: a + b,
    "-": lambda a, b: a - b,
    "*": lambda a, b: a * b,
    "/": _fdiv,
    "%": _fmod,
    "^": _pow,
}


def _minmax(name: str, args):
    # Rust's f64::min/max ignore NaN.
    finite = [a for a in args if not math.isnan(a)]
    if not finite:
        return math.nan
    return min(finite) if name == "min" else max(finite)


def _call(name: str, args):
    if name in _FLOAT_FUNCTIONS:
        return _FLOAT_FUNCTIONS[name][1](*args)
    if name in ("min", "max"):
        return _minmax(name, args)
    # if(cond, a, b): every argument is evaluated, as in evalexpr.
    return args[1] if args[0] else args[2]


class TimeExpr:
    """A parsed expression of `t`; `eval(t)` gives a float (seconds for delays)."""

    def __init__(self, text: str):
        if not isinstance(text, str):
            raise ExprError(f"an expression must be a string, got {text!r}")
        self.text = text
        parser = _Parser(text)
        self.node = parser.parse()
        if _kind(self.node, parser.error) == "bool":
            raise parser.error("it gives a boolean, not a number")
        self.uses_tau = self._uses_tau(self.node)

    @staticmethod
    def _uses_tau(node) -> bool:
        kind = node[0]
        if kind == "name":
            return node[1].startswith("tau")
        if kind in ("const", "int"):
            return False
        if kind in ("neg", "not"):
            return TimeExpr._uses_tau(node[1])
        if kind == "bin":
            return TimeExpr._uses_tau(node[2]) or TimeExpr._uses_tau(node[3])
        return any(TimeExpr._uses_tau(a) for a in node[2])

    def _value(self, node, env):
        kind = node[0]
        if kind in ("const", "int"):
            return node[1]
        if kind == "name":
            return env[node[1]]
        if kind == "bin":
            return _BINARY[node[1]](self._value(node[2], env), self._value(node[3], env))
        if kind == "neg":
            return -self._value(node[1], env)
        if kind == "not":
            return not self._value(node[1], env)
        return _call(node[1], [self._value(a, env) for a in node[2]])

    def eval(self, t: float) -> float:
        env = {"t": t, "pi": PI, "math::pi": PI, "e": E, "math::e": E}
        if self.uses_tau:
            env.update(tau1=tau1(t), tau2=tau2(t), tau3=tau3(t))
        return self._value(self.node, env)
