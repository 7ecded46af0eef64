"""Translate a coefficient formula, written as in the source, into a JSBSim ``<function>`` body.

Formulas use Python arithmetic syntax (``+ - * / **``, unary minus, ``sin cos tan``, and
``min max`` of two or more arguments, JSBSim's ``<min>``/``<max>``) over
symbols that the aircraft's table file binds to JSBSim properties. The translation is
literal: every constant and every operation of the source formula appears once in the XML,
so what JSBSim evaluates is the source formula and not an approximation of it.
"""

from __future__ import annotations

import ast
import xml.etree.ElementTree as ET
from collections.abc import Mapping

from sortie.errors import ModelError

_BINARY_TAGS = {ast.Add: "sum", ast.Sub: "difference", ast.Mult: "product", ast.Div: "quotient", ast.Pow: "pow"}
_FLATTENED = {"sum", "product"}  # associative operations: chains become one n-ary element
_FUNCTIONS = {"sin", "cos", "tan", "min", "max"}
_VARIADIC = {"min", "max"}  # two or more arguments; the others take one


def parse_formula(formula: str, *, where: str) -> ast.expr:
    """Parse ``formula`` into an expression tree; ``where`` names it in error messages."""
    try:
        tree = ast.parse(formula, mode="eval")
    except SyntaxError as exc:
        raise ModelError(f"{where}: formula {formula!r} is not valid arithmetic ({exc.msg})") from None
    return tree.body


def formula_symbols(formula: str, *, where: str) -> set[str]:
    """Names of the symbols a formula uses (functions excluded)."""
    tree = parse_formula(formula, where=where)
    return {
        node.id
        for node in ast.walk(tree)
        if isinstance(node, ast.Name) and node.id not in _FUNCTIONS
    }


def formula_to_xml(formula: str, symbols: Mapping[str, str], *, where: str) -> ET.Element:
    """Return the JSBSim element computing ``formula``, symbols replaced by their properties.

    Parameters
    ----------
    formula
        Arithmetic over symbol names, e.g. ``"0.0013*alpha**2 - 0.00438*alpha + 0.1423"``.
    symbols
        Symbol name -> JSBSim property name.
    where
        Location of the formula (file and key), used in error messages.
    """
    return _translate(parse_formula(formula, where=where), symbols, formula, where)


def _translate(node: ast.expr, symbols: Mapping[str, str], formula: str, where: str) -> ET.Element:
    if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)) and not isinstance(node.value, bool):
        return _value(float(node.value))
    if isinstance(node, ast.Name):
        if node.id not in symbols:
            raise ModelError(
                f"{where}: formula {formula!r} uses unknown symbol {node.id!r}; "
                f"defined symbols: {', '.join(sorted(symbols))}"
            )
        element = ET.Element("property")
        element.text = symbols[node.id]
        return element
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
        operand = node.operand
        sign = -1.0 if isinstance(node.op, ast.USub) else 1.0
        if isinstance(operand, ast.Constant) and isinstance(operand.value, (int, float)):
            return _value(sign * float(operand.value))
        inner = _translate(operand, symbols, formula, where)
        if sign > 0:
            return inner
        product = ET.Element("product")
        product.append(_value(-1.0))
        product.append(inner)
        return product
    if isinstance(node, ast.BinOp) and type(node.op) in _BINARY_TAGS:
        tag = _BINARY_TAGS[type(node.op)]
        element = ET.Element(tag)
        for side in (node.left, node.right):
            child = _translate(side, symbols, formula, where)
            if tag in _FLATTENED and child.tag == tag:
                element.extend(list(child))
            else:
                element.append(child)
        return element
    if (
        isinstance(node, ast.Call)
        and isinstance(node.func, ast.Name)
        and node.func.id in _FUNCTIONS
        and (len(node.args) >= 2 if node.func.id in _VARIADIC else len(node.args) == 1)
        and not node.keywords
    ):
        element = ET.Element(node.func.id)
        element.extend(_translate(arg, symbols, formula, where) for arg in node.args)
        return element
    raise ModelError(
        f"{where}: formula {formula!r} contains {ast.unparse(node)!r}, which is not supported; "
        f"expected numbers, symbols, + - * / **, unary minus, sin cos tan of one argument and min max of two or more"
    )


def _value(number: float) -> ET.Element:
    element = ET.Element("value")
    element.text = repr(number)
    return element
