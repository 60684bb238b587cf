"""Safe parsing of the arithmetic expressions a model file may contain.

A numeric field of a model may be a number or an expression of named parameters such as
``rF*sin(lambda) - c*cos(lambda)``.  The text is parsed with Python's :mod:`ast` and the tree is
walked against a whitelist (numbers, names, + - * / **, unary minus and a fixed set of functions),
building SymPy objects directly.  Nothing is ever passed to ``eval``: an attribute access, a
subscript, a lambda or a string literal is simply not in the grammar.
"""
from __future__ import annotations

import ast
import io
import keyword
import math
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


_KW = "_kw_"  # prefix given to model names that are Python keywords (e.g. the tilt 'lambda')


def _rename_keywords(text: str) -> str:
    """Rename Python keywords used as names, so that ``sin(lambda)`` parses."""
    try:
        tokens = list(tokenize.generate_tokens(io.StringIO(text).readline))
    except (tokenize.TokenError, IndentationError, SyntaxError) as exc:
        raise ExprError(f"cannot parse '{text}': {exc}") from None
    out = []
    for tok in tokens:
        if tok.type == tokenize.NAME and keyword.iskeyword(tok.string) and tok.string not in ("and", "or", "not"):
            tok = tok._replace(string=_KW + tok.string)
        out.append(tok)
    return tokenize.untokenize(out)


class ExprError(ValueError):
    """The text is not an expression of the model language."""


def _number(value):
    if isinstance(value, bool):
        raise ExprError("booleans are not numbers")
    if isinstance(value, int):
        if abs(value) > 10**30:
            raise ExprError(f"integer {value} is too large")
        return sp.Integer(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ExprError("number is not finite")
        return sp.Float(repr(value), 17) if value != int(value) or abs(value) > 2**53 else sp.Integer(int(value))
    raise ExprError(f"unsupported literal {value!r}")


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
        raise ExprError(f"unknown name '{node.id}'")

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
        if isinstance(op, ast.Add):
            return left + right
        if isinstance(op, ast.Sub):
            return left - right
        if isinstance(op, ast.Mult):
            return left * right
        if isinstance(op, ast.Div):
            if right == 0:
                raise ExprError("division by zero")
            return left / right
        if isinstance(op, ast.Pow):
            if right.is_number and (not right.is_finite or abs(float(right)) > MAX_EXPONENT):
                raise ExprError("exponent is too large")
            return left ** right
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
        try:
            return FUNCTIONS[node.func.id](*args)
        except TypeError as exc:
            raise ExprError(f"bad call of {node.func.id}: {exc}") from None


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
    try:
        tree = ast.parse(_rename_keywords(text.strip().replace("^", "**")).strip(), mode="eval")
    except (SyntaxError, ValueError) as exc:
        raise ExprError(f"cannot parse '{text}': {getattr(exc, 'msg', exc)}") from None
    try:
        value = _Builder(symbols, functions, conditions).visit(tree)
    except RecursionError:
        raise ExprError("expression is nested too deeply") from None
    value = sp.sympify(value)
    if isinstance(value, (sp.logic.boolalg.Boolean, sp.core.relational.Relational)):
        return value
    if value.has(sp.zoo, sp.nan, sp.oo, -sp.oo):
        raise ExprError(f"'{text}' is not finite")
    return value
