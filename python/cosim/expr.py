"""Expressions of time `t` in the scenario files (evalexpr syntax), evaluated in Python.

The harness evaluates these strings with the Rust crate evalexpr (cosim/src/expr.rs).
This module reads the same text without `eval`: a small tokenizer and parser for the
subset below, evaluated with evalexpr's rules so both masters get the same bits:

- numbers: `2` is an integer, `2.0`, `.5`, `1e-3` are floats; `true`, `false`;
- names: `t` (s), `pi`, `math::pi`, `e`, `math::e`, and the paper's delay profiles in
  seconds `tau1 = 0.010 + 0.005*sin(pi*t)`, `tau2 = 0.020 + 0.005*cos(0.5*pi*t)`,
  `tau3 = 0.030 + 0.005*cos(pi*t)*sin(0.5*pi*t)`;
- operators, loosest first, all left-associative: `||`, `&&`, `== != < <= > >=`,
  `+ -`, `* / %`, unary `-` and `!`, `^` (power, so `-a^2` is `-(a^2)` and `a^b^c`
  is `(a^b)^c`), parentheses;
- functions, with their arguments in parentheses: `math::sin cos tan asin acos atan
  atan2 sinh cosh tanh asinh acosh atanh exp exp2 ln log log2 log10 pow sqrt cbrt abs`,
  `floor`, `ceil`, `round`, `min`, `max`, `if(cond, a, b)`.

evalexpr's arithmetic: two integers give an integer (`1/2` is 0, truncated; an overflow
is an error), anything with a float gives a float; `==` compares type and value (`1 ==
1.0` is false). Everything else (strings, assignments, `;`, `random`, a function without
parentheses, `a^-b`: write `a^(-b)`) is refused with a message naming the text.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import math
import re

PI = math.pi
E = math.e
I64_MIN = -(2**63)
I64_MAX = 2**63 - 1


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


# name -> (number of arguments, function of floats); the result is a float.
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
    "floor": (1, _floor),
    "ceil": (1, _ceil),
    "round": (1, _round),
}
_OTHER_FUNCTIONS = ("math::abs", "min", "max", "if")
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
            if re.fullmatch(r"\d+", v) and int(v) <= I64_MAX:
                return ("const", int(v))
            return ("const", float(v))
        if kind == "op" and v == "(":
            node = self.binary(0)
            self.expect(")")
            return node
        if kind == "name":
            if v in ("true", "false"):
                return ("const", v == "true")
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


def _type_name(v) -> str:
    if isinstance(v, bool):
        return "boolean"
    if isinstance(v, int):
        return "int"
    return "float"


def _checked(i: int) -> int:
    if i < I64_MIN or i > I64_MAX:
        raise ExprError("integer overflow")
    return i


def _number(v) -> float:
    if isinstance(v, bool):
        raise ExprError(f"expected a number, got the boolean {str(v).lower()}")
    return float(v)


def _is_int(v) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _trunc_div(a: int, b: int) -> int:
    q = abs(a) // abs(b)
    return q if (a >= 0) == (b >= 0) else -q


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


def _binary(op: str, a, b):
    if op in ("==", "!="):
        same = type(a) is type(b) and a == b
        return same if op == "==" else not same
    if op in ("&&", "||"):
        if not (isinstance(a, bool) and isinstance(b, bool)):
            raise ExprError(f'"{op}" needs booleans, got {_type_name(a)} and {_type_name(b)}')
        return (a and b) if op == "&&" else (a or b)
    if op in ("<", "<=", ">", ">="):
        if _is_int(a) and _is_int(b):
            x, y = a, b
        else:
            x, y = _number(a), _number(b)
        return {"<": x < y, "<=": x <= y, ">": x > y, ">=": x >= y}[op]
    if op == "^":
        return _pow(_number(a), _number(b))
    if _is_int(a) and _is_int(b):
        if op == "+":
            return _checked(a + b)
        if op == "-":
            return _checked(a - b)
        if op == "*":
            return _checked(a * b)
        if b == 0:
            raise ExprError("integer division by zero")
        q = _checked(_trunc_div(a, b))
        return q if op == "/" else a - b * q
    x, y = _number(a), _number(b)
    if op == "+":
        return x + y
    if op == "-":
        return x - y
    if op == "*":
        return x * y
    if op == "/":
        return _fdiv(x, y)
    return _fmod(x, y)


def _minmax(name: str, args):
    is_min = name == "min"
    best_int = I64_MAX if is_min else I64_MIN
    best_float = math.inf if is_min else -math.inf
    for a in args:
        if _is_int(a):
            best_int = min(best_int, a) if is_min else max(best_int, a)
        elif isinstance(a, float):
            # Rust's f64::min/max ignore NaN.
            if not math.isnan(a):
                best_float = min(best_float, a) if is_min else max(best_float, a)
        else:
            raise ExprError(f"{name} needs numbers, got a boolean")
    if (float(best_int) < best_float) if is_min else (float(best_int) > best_float):
        return best_int
    return best_float


def _call(name: str, args):
    if name in _FLOAT_FUNCTIONS:
        n, f = _FLOAT_FUNCTIONS[name]
        if len(args) != n:
            raise ExprError(f"{name} takes {n} argument{'s' if n > 1 else ''}, got {len(args)}")
        return f(*(_number(a) for a in args))
    if name == "math::abs":
        if len(args) != 1:
            raise ExprError(f"math::abs takes 1 argument, got {len(args)}")
        a = args[0]
        if _is_int(a):
            return _checked(abs(a))
        return abs(_number(a))
    if name in ("min", "max"):
        if len(args) < 2:
            raise ExprError(f"{name} takes a list of at least 2 numbers, got {len(args)}")
        return _minmax(name, args)
    # if(cond, a, b): every argument is evaluated, as in evalexpr.
    if len(args) != 3:
        raise ExprError(f"if takes 3 arguments (condition, then, else), got {len(args)}")
    if not isinstance(args[0], bool):
        raise ExprError(f"the condition of if must be a boolean, got {_type_name(args[0])}")
    return args[1] if args[0] else args[2]


class TimeExpr:
    """A parsed expression of `t`; `eval(t)` gives a float (seconds for delays)."""

    def __init__(self, text: str):
        if not isinstance(text, str):
            raise ExprError(f"an expression must be a string, got {text!r}")
        self.text = text
        self.node = _Parser(text).parse()
        self.uses_tau = self._uses_tau(self.node)
        # Evaluate once so a type error (a boolean result) shows before the run.
        self.eval(0.0)

    @staticmethod
    def _uses_tau(node) -> bool:
        kind = node[0]
        if kind == "name":
            return node[1].startswith("tau")
        if kind == "const":
            return False
        if kind in ("neg", "not"):
            return TimeExpr._uses_tau(node[1])
        if kind == "bin":
            return TimeExpr._uses_tau(node[2]) or TimeExpr._uses_tau(node[3])
        return any(TimeExpr._uses_tau(a) for a in node[2])

    def _value(self, node, env):
        kind = node[0]
        if kind == "const":
            return node[1]
        if kind == "name":
            return env[node[1]]
        if kind == "bin":
            return _binary(node[1], self._value(node[2], env), self._value(node[3], env))
        if kind == "neg":
            v = self._value(node[1], env)
            return _checked(-v) if _is_int(v) else -_number(v)
        if kind == "not":
            v = self._value(node[1], env)
            if not isinstance(v, bool):
                raise ExprError(f'"!" needs a boolean, got {_type_name(v)}')
            return not v
        return _call(node[1], [self._value(a, env) for a in node[2]])

    def eval(self, t: float) -> float:
        env = {"t": t, "pi": PI, "math::pi": PI, "e": E, "math::e": E}
        if self.uses_tau:
            env.update(tau1=tau1(t), tau2=tau2(t), tau3=tau3(t))
        try:
            v = self._value(self.node, env)
        except ExprError as e:
            raise ExprError(f'expression "{self.text}" fails at t = {t}: {e}') from None
        if isinstance(v, bool):
            raise ExprError(f'expression "{self.text}" gives {str(v).lower()} at t = {t}, not a number')
        return float(v)
