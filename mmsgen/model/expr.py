"""Safe parsing of the arithmetic expressions a model file may contain.

A numeric field of a model may be a number or an expression of named parameters such as
``rF*sin(lambda) - c*cos(lambda)``.  The text is parsed with Python's :mod:`ast` and the tree is
walked against a whitelist (numbers, names, + - * / **, unary minus and a fixed set of functions),
building SymPy objects directly.  Nothing is ever passed to ``eval``: an attribute access, a
subscript, a lambda or a string literal is simply not in the grammar.

Expressions are bounded before any work is spent on them: the text's length, the nesting depth,
ASCII text only (Python folds look-alike letters such as a fullwidth 'm' into 'm'), numbers no
larger than 1e300 (an integer power is refused before it is computed), and the size of the tree
an expression stands for once derived entries are substituted (counted on the shared DAG, so a
chain of doublings is refused in linear time). Values are computed in floating point
(:func:`float_value`), which overflows where an arbitrary-precision evaluation of
``exp(exp(exp(100)))`` would run for ever.
"""
from __future__ import annotations

import ast
import io
import keyword
import math
import operator
import tokenize

import sympy as sp

FUNCTIONS = {
    "sin": sp.sin, "cos": sp.cos, "tan": sp.tan,
    "asin": sp.asin, "acos": sp.acos, "atan": sp.atan, "atan2": sp.atan2,
    "sinh": sp.sinh, "cosh": sp.cosh, "tanh": sp.tanh,
    "sqrt": sp.sqrt, "exp": sp.exp, "log": sp.log,
    "Abs": sp.Abs, "abs": sp.Abs, "sign": sp.sign,
    "Min": sp.Min, "Max": sp.Max, "min": sp.Min, "max": sp.Max,
}
CONSTANTS = {"pi": sp.pi, "E": sp.E}
MAX_LENGTH = 2000
MAX_DEPTH = 60
MAX_EXPONENT = 64
MAX_MAGNITUDE = 1e300   # a number written or computed in an expression
MAX_TREE = 20000        # operations an expression stands for once the derived entries it names are substituted


_KW = "_kw_"  # prefix given to model names that are Python keywords (e.g. the tilt 'lambda')


def _rename_keywords(text: str) -> str:
    """Rename Python keywords used as names, so that ``sin(lambda)`` parses."""
    try:
        tokens = list(tokenize.generate_tokens(io.StringIO(text).readline))
    except (tokenize.TokenError, IndentationError, SyntaxError) as exc:
        raise ExprError(f"cannot parse '{shortened(text)}': {exc}") from None
    out = []
    for tok in tokens:
        if tok.type == tokenize.NAME and keyword.iskeyword(tok.string) and tok.string not in ("and", "or", "not"):
            tok = tok._replace(string=_KW + tok.string)
        out.append(tok)
    return tokenize.untokenize(out)


class ExprError(ValueError):
    """The text is not an expression of the model language."""


def shortened(text: str, limit: int = 80, unit: str = "characters") -> str:
    """``text`` as a message quotes it: whole up to ``limit`` characters, else its ends around
    '...' and its length in ``unit`` (a 2,000-character expression made a 2 kB error line)."""
    text = str(text)
    if len(text) <= limit:
        return text
    return f"{text[:limit // 2]}...{text[-(limit // 4):]} ({len(text):,} {unit})"


def _number(value):
    if isinstance(value, bool):
        raise ExprError("booleans are not numbers")
    if isinstance(value, int):
        if abs(value) > 10**30:
            raise ExprError(f"integer {shortened(str(value), 12, 'digits')} is too large")   # 1,999 digits: 2 kB
        return sp.Integer(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ExprError("number is not finite")
        return sp.Float(repr(value), 17) if value != int(value) or abs(value) > 2**53 else sp.Integer(int(value))
    raise ExprError(f"unsupported literal {value!r}")


def _inexact(*args) -> bool:
    """Whether these operands are numbers, one of them written with a decimal point or an exponent
    (a Float): such an operation is computed in double precision, as the loader computes every
    value (docs/models.md), and its result stands for it. SymPy's own evaluation of a Float
    carries 17 digits through the operation and reduces a trigonometric argument in that
    precision: sin(1e300) came out 0.985, neither the double -0.818 nor the exact 0.884. Exact
    numbers (17, 1/3, pi/10) stay exact."""
    return bool(args) and all(sp.sympify(a).is_number for a in args) and any(sp.sympify(a).has(sp.Float)
                                                                                for a in args)


_DOUBLE_OPS = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul, ast.Div: operator.truediv,
               ast.Pow: operator.pow}


def _in_double(compute, what: str = "") -> sp.Expr:
    """The number ``compute()`` gives in double precision, as a literal of that exact value."""
    prefix = f"{what}(...): " if what else ""
    try:
        value = compute()
    except ZeroDivisionError:
        raise ExprError(f"{prefix}division by zero") from None
    except OverflowError:
        raise ExprError(f"{prefix}value is too large (beyond 1e300)") from None
    except ExprError as exc:
        raise ExprError(f"{prefix}{exc}") from None
    if isinstance(value, complex):
        raise ExprError(f"{prefix}not a real number (outside the function's domain)")
    if not math.isfinite(value) or abs(value) > MAX_MAGNITUDE:
        raise ExprError(f"{prefix}value is not finite or too large (beyond 1e300)")
    return _number(value)


class _Builder(ast.NodeVisitor):
    def __init__(self, symbols: dict[str, sp.Symbol], functions: dict | None = None, conditions: bool = False):
        self.symbols = symbols
        self.functions = functions or {}
        self.conditions = conditions
        self.depth = 0

    def visit(self, node):
        self.depth += 1
        if self.depth > MAX_DEPTH:
            raise ExprError("expression is nested too deeply")
        try:
            return super().visit(node)
        finally:
            self.depth -= 1

    def generic_visit(self, node):
        raise ExprError(f"'{type(node).__name__}' is not allowed in an expression")

    def visit_Expression(self, node):
        return self.visit(node.body)

    def visit_Constant(self, node):
        return _number(node.value)

    def visit_Name(self, node):
        name = node.id[len(_KW):] if node.id.startswith(_KW) else node.id
        if name in self.symbols:
            return self.symbols[name]
        if node.id in CONSTANTS:
            return CONSTANTS[node.id]
        raise ExprError(f"unknown name '{name}'")

    def visit_UnaryOp(self, node):
        operand = self.visit(node.operand)
        if isinstance(node.op, ast.USub):
            return -operand
        if isinstance(node.op, ast.UAdd):
            return operand
        raise ExprError("only unary + and - are allowed")

    def visit_BinOp(self, node):
        left, right = self.visit(node.left), self.visit(node.right)
        op = node.op
        if _inexact(left, right) and type(op) in _DOUBLE_OPS:
            return _in_double(lambda: _DOUBLE_OPS[type(op)](float(left), float(right)))
        if isinstance(op, ast.Add):
            return _bounded(left + right)
        if isinstance(op, ast.Sub):
            return _bounded(left - right)
        if isinstance(op, ast.Mult):
            return _bounded(left * right)
        if isinstance(op, ast.Div):
            if right == 0:
                raise ExprError("division by zero")
            return _bounded(left / right)
        if isinstance(op, ast.Pow):
            if right.is_number and (not right.is_finite or abs(float(right)) > MAX_EXPONENT):
                raise ExprError("exponent is too large")
            if left.is_Number and right.is_Number and left != 0:
                # |left|^right estimated in logarithms before sympy computes it exactly
                if abs(float(right) * math.log10(abs(float(left)) if abs(left) < 1e300 else 300.0)) > 300:
                    raise ExprError("value is too large (beyond 1e300)")
            return _bounded(left ** right)
        raise ExprError(f"operator '{type(op).__name__}' is not allowed")

    def visit_Compare(self, node):
        if not self.conditions:
            raise ExprError("comparisons are only allowed in the conditions of a piecewise definition")
        ops = {ast.Lt: sp.Lt, ast.LtE: sp.Le, ast.Gt: sp.Gt, ast.GtE: sp.Ge}
        left, out = self.visit(node.left), []
        for op, right_node in zip(node.ops, node.comparators):
            if type(op) not in ops:
                raise ExprError("only <, <=, > and >= compare")
            right = self.visit(right_node)
            out.append(ops[type(op)](left, right))
            left = right
        return sp.And(*out) if len(out) > 1 else out[0]

    def visit_BoolOp(self, node):
        if not self.conditions:
            raise ExprError("'and'/'or' are only allowed in the conditions of a piecewise definition")
        args = [self.visit(v) for v in node.values]
        return sp.And(*args) if isinstance(node.op, ast.And) else sp.Or(*args)

    def visit_Call(self, node):
        if isinstance(node.func, ast.Name) and node.func.id in self.functions:
            if node.keywords:
                raise ExprError("keyword arguments are not allowed")
            fn = self.functions[node.func.id]
            args = [self.visit(a) for a in node.args]
            if len(args) != len(fn.variables):
                raise ExprError(f"{node.func.id} takes {len(fn.variables)} arguments, got {len(args)}")
            return fn(*args)
        if not isinstance(node.func, ast.Name):
            raise ExprError(f"calling '{ast.unparse(node.func)}' is not allowed "
                            f"(functions: {', '.join(sorted(FUNCTIONS))})")
        if node.func.id not in FUNCTIONS:
            raise ExprError(f"unknown function '{node.func.id}' (functions: {', '.join(sorted(FUNCTIONS))})")
        if node.keywords:
            raise ExprError("keyword arguments are not allowed")
        args = [self.visit(a) for a in node.args]
        if _inexact(*args):
            try:
                unevaluated = FUNCTIONS[node.func.id](*args, evaluate=False)
            except (TypeError, ValueError):
                raise ExprError(f"bad call of {node.func.id} with {len(args)} argument{'s' * (len(args) != 1)}") from None
            return _in_double(lambda: float_value(unevaluated, {}), node.func.id)
        try:
            value = FUNCTIONS[node.func.id](*args)
        except (TypeError, ValueError):
            raise ExprError(f"bad call of {node.func.id} with {len(args)} argument{'s' * (len(args) != 1)}") from None
        if all(sp.sympify(a).is_number for a in args):
            try:                       # a constant call: its value now, in floating point
                float_value(value, {})
            except ExprError as exc:
                raise ExprError(f"{node.func.id}(...): {exc}") from None
        return value


def parse_expr(text, symbols: dict[str, sp.Symbol], functions: dict | None = None,
               conditions: bool = False) -> sp.Expr:
    """Parse ``text`` (a number or an expression string) into SymPy, names from ``symbols``;
    ``functions`` are extra callables (sympy Lambdas), ``conditions`` allows comparisons."""
    if isinstance(text, (int, float)) and not isinstance(text, bool):
        return _number(text)
    if not isinstance(text, str):
        raise ExprError(f"expected a number or an expression, got {type(text).__name__}")
    if len(text) > MAX_LENGTH:
        raise ExprError(f"expression longer than {MAX_LENGTH} characters")
    if not text.strip():
        raise ExprError("empty expression")
    odd = next((c for c in text if ord(c) > 126 or (ord(c) < 32 and c not in "\t\n")), None)
    if odd is not None:
        raise ExprError(f"character {odd!r} (U+{ord(odd):04X}) is not allowed: expressions are ASCII "
                        "(names are letters, digits and _)")
    try:
        tree = ast.parse(_rename_keywords(text.strip().replace("^", "**")).strip(), mode="eval")
    except (SyntaxError, ValueError) as exc:
        raise ExprError(f"cannot parse '{shortened(text)}': {getattr(exc, 'msg', exc)}") from None
    try:
        value = _Builder(symbols, functions, conditions).visit(tree)
    except RecursionError:
        raise ExprError("expression is nested too deeply") from None
    value = sp.sympify(value)
    size = tree_size(value)
    if size > MAX_TREE:
        raise ExprError(f"expression stands for more than {MAX_TREE:,} operations once the derived entries it "
                        "names are written out")
    if isinstance(value, (sp.logic.boolalg.Boolean, sp.core.relational.Relational)):
        return value
    if value.has(sp.zoo, sp.nan, sp.oo, -sp.oo):
        raise ExprError(f"'{shortened(text)}' is not finite")
    return value


def _bounded(value):
    """``value`` unless it is a number beyond MAX_MAGNITUDE (exact arithmetic would go on)."""
    if value.is_Number and value.is_finite and value != 0 and not (abs(value) <= MAX_MAGNITUDE):
        raise ExprError("value is too large (beyond 1e300)")
    return value


def _postorder(expr, combine):
    """``combine(node, values of its arguments)`` for every distinct node of ``expr``, children
    first, without recursion (deep expressions) and once per node of the shared DAG; returns the
    root's value."""
    memo = {}
    stack = [(expr, False)]
    while stack:
        node, done = stack.pop()
        if node in memo:
            continue
        if done:
            memo[node] = combine(node, [memo[a] for a in node.args])
        else:
            stack.append((node, True))
            stack.extend((a, False) for a in node.args if a not in memo)
    return memo[expr]


def tree_size(expr, limit: int = MAX_TREE) -> int:
    """The number of nodes of ``expr`` as a tree (a shared subexpression counts each time it is
    used), computed on the DAG in time linear in its distinct nodes; stops past ``limit``."""
    return _postorder(expr, lambda node, sizes: min(1 + sum(sizes), limit + 1))


_MATH = {sp.sin: math.sin, sp.cos: math.cos, sp.tan: math.tan, sp.asin: math.asin, sp.acos: math.acos,
         sp.atan: math.atan, sp.sinh: math.sinh, sp.cosh: math.cosh, sp.tanh: math.tanh, sp.exp: math.exp,
         sp.log: math.log, sp.Abs: abs, sp.sign: lambda v: float((v > 0) - (v < 0)), sp.atan2: math.atan2}


def float_value(expr, values: dict) -> float:
    """The value of ``expr`` in double precision, ``values`` giving its symbols (symbol -> float):
    one pass over the distinct nodes, and an overflow, a complex value or a division by zero an
    ExprError instead of a number (never an arbitrary-precision evaluation, which a nested
    exponential keeps busy for ever)."""
    return _postorder(sp.sympify(expr), lambda node, args: _node_value(node, args, values))


def _node_value(node, args, values):
    try:
        if node.is_Symbol:
            if node not in values:
                raise ExprError(f"'{node}' has no value")
            out = float(values[node])
        elif node.is_Number or node in (sp.pi, sp.E):
            out = float(node)
        elif node.is_Add:
            out = math.fsum(args)
        elif node.is_Mul:
            out = math.prod(args)
        elif node.is_Pow:
            base, exp = args
            if base == 0 and exp < 0:
                raise ExprError("divides by zero")
            out = base ** exp
            if isinstance(out, complex):
                raise ExprError("not a real number (outside the function's domain)")
        elif node.func in _MATH:
            out = _MATH[node.func](*args)
        elif node.func in (sp.Min, sp.Max):
            out = (min if node.func is sp.Min else max)(args)
        elif isinstance(node, sp.Piecewise):
            out = next((v for v, c in args if c), math.nan)
        elif isinstance(node, sp.functions.elementary.piecewise.ExprCondPair):
            return tuple(args)
        elif isinstance(node, sp.core.relational.Relational):
            out = {"<": args[0] < args[1], "<=": args[0] <= args[1], ">": args[0] > args[1],
                   ">=": args[0] >= args[1], "==": args[0] == args[1], "!=": args[0] != args[1]}[node.rel_op]
        elif isinstance(node, (sp.And, sp.Or, sp.Not)) or node in (sp.true, sp.false):
            out = (all(args) if isinstance(node, sp.And) else any(args) if isinstance(node, sp.Or)
                   else (not args[0]) if isinstance(node, sp.Not) else bool(node))
        elif isinstance(node, sp.core.containers.Tuple) or isinstance(node, sp.logic.boolalg.BooleanAtom):
            out = bool(node)
        else:
            out = float(sp.N(node.func(*[sp.Float(a) for a in args]), 17))
    except ExprError:
        raise
    except ZeroDivisionError:
        raise ExprError("divides by zero") from None
    except OverflowError:
        raise ExprError("overflows: not finite") from None
    except (ValueError, TypeError):
        raise ExprError("not a real number (outside the function's domain)") from None
    if isinstance(out, float) and not math.isfinite(out):
        raise ExprError("not finite")
    return out
