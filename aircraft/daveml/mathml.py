"""MathML (content markup) as DAVE-ML uses it, translated into JSBSim ``<function>`` elements.

The translation is literal: each MathML operator becomes the JSBSim operation of the same
meaning, each ``<cn>`` a ``<value>``, each ``<ci>`` the ``<property>`` of that variable. An
element without a JSBSim counterpart is an error naming the file, the variable and the element.
:func:`evaluate_mathml` computes the same expression in Python, for values the builder needs as
numbers (mass properties).
"""

from __future__ import annotations

import math
import operator
import xml.etree.ElementTree as ET
from collections.abc import Callable, Mapping
from functools import reduce

from sortie.errors import DaveMLError

# MathML operator -> (JSBSim element, arity: "n" for n-ary, or the exact count of arguments)
_OPERATORS = {
    "plus": ("sum", "n"), "times": ("product", "n"), "divide": ("quotient", 2), "power": ("pow", 2),
    "abs": ("abs", 1), "sin": ("sin", 1), "cos": ("cos", 1), "tan": ("tan", 1), "arcsin": ("asin", 1),
    "arccos": ("acos", 1), "arctan": ("atan", 1), "exp": ("exp", 1), "ln": ("ln", 1), "floor": ("floor", 1),
    "ceiling": ("ceil", 1), "min": ("min", "n"), "max": ("max", "n"), "lt": ("lt", 2), "leq": ("le", 2),
    "gt": ("gt", 2), "geq": ("ge", 2), "eq": ("eq", 2), "neq": ("nq", 2), "and": ("and", "n"),
    "or": ("or", "n"), "not": ("not", 1),
}
_CSYMBOLS = {"atan2": ("atan2", 2)}  # DAVE-ML's function space: atan2(y, x)
_PYTHON = {
    "sum": lambda *a: math.fsum(a), "product": lambda *a: reduce(operator.mul, a, 1.0),
    "quotient": operator.truediv, "pow": math.pow, "abs": abs, "sin": math.sin, "cos": math.cos,
    "tan": math.tan, "asin": math.asin, "acos": math.acos, "atan": math.atan, "exp": math.exp,
    "ln": math.log, "floor": math.floor, "ceil": math.ceil, "min": min, "max": max,
    "lt": lambda a, b: float(a < b), "le": lambda a, b: float(a <= b), "gt": lambda a, b: float(a > b),
    "ge": lambda a, b: float(a >= b), "eq": lambda a, b: float(a == b), "nq": lambda a, b: float(a != b),
    "and": lambda *a: float(all(a)), "or": lambda *a: float(any(a)), "not": lambda a: float(not a),
    "atan2": math.atan2, "difference": operator.sub,
}


def mathml_symbols(math_element: ET.Element) -> set[str]:
    """The variables (``<ci>``) an expression uses."""
    return {"".join(e.itertext()).strip() for e in math_element.iter() if local_name(e) == "ci"}


def mathml_to_xml(math_element: ET.Element, properties: Mapping[str, str], *, where: str) -> ET.Element:
    """Return the JSBSim element computing the ``<math>`` expression.

    Parameters
    ----------
    math_element
        A MathML ``<math>`` element holding one expression.
    properties
        varID -> the JSBSim property holding that variable.
    where
        File and variable, for error messages.
    """
    return _Translator(properties, where).node(_only_child(math_element, where))


def evaluate_mathml(math_element: ET.Element, values: Mapping[str, float], *, where: str) -> float:
    """The value of the ``<math>`` expression for the given variable values (varID -> value)."""
    return _Evaluator(values, where).node(_only_child(math_element, where))


class _Walker:
    """The MathML forms both the translator and the evaluator accept, in one place."""

    def __init__(self, where: str) -> None:
        self.where = where

    def node(self, element: ET.Element):
        tag = local_name(element)
        if tag == "cn":
            return self.number(_number(element, self.where))
        if tag == "ci":
            return self.symbol("".join(element.itertext()).strip())
        if tag == "apply":
            return self.apply(element)
        if tag == "piecewise":
            return self.piecewise(element)
        self.unsupported(tag)

    def apply(self, element: ET.Element):
        if len(element) == 0:
            raise DaveMLError(f"{self.where}: an empty MathML <apply>")
        head, args = element[0], list(element[1:])
        tag = local_name(head)
        if tag == "piecewise" and not args:  # <apply><piecewise>...</piecewise></apply>, as S-119 files write it
            return self.piecewise(head)
        if tag == "csymbol":
            name = "".join(head.itertext()).strip()
            if name not in _CSYMBOLS:
                self.unsupported(f"csymbol {name}")
            jsbsim_tag, arity = _CSYMBOLS[name]
        elif tag == "minus":
            if len(args) == 1:
                return self.operation("product", [self.number(-1.0), self.node(args[0])])
            jsbsim_tag, arity = "difference", 2
        elif tag == "root":
            if any(local_name(a) == "degree" for a in args):
                self.unsupported("root with <degree>")
            jsbsim_tag, arity = "pow", 1
            self.check_arity(tag, args, 1)
            return self.operation("pow", [self.node(args[0]), self.number(0.5)])
        elif tag in _OPERATORS:
            jsbsim_tag, arity = _OPERATORS[tag]
        else:
            self.unsupported(tag)
        self.check_arity(tag, args, arity)
        if tag == "plus" and len(args) == 1:
            return self.node(args[0])
        return self.operation(jsbsim_tag, [self.node(a) for a in args])

    def check_arity(self, tag: str, args: list, arity) -> None:
        if (arity == "n" and not args) or (arity != "n" and len(args) != arity):
            expected = "at least one argument" if arity == "n" else f"{arity} argument(s)"
            raise DaveMLError(f"{self.where}: MathML <{tag}> has {len(args)} argument(s), expected {expected}")

    def piecewise(self, element: ET.Element):
        pieces, otherwise = [], None
        for child in element:
            tag = local_name(child)
            if tag == "piece" and len(child) == 2:
                pieces.append((child[0], child[1]))
            elif tag == "otherwise" and len(child) == 1 and otherwise is None:
                otherwise = child[0]
            else:
                raise DaveMLError(f"{self.where}: MathML <piecewise> holds a malformed <{tag}>")
        if otherwise is None:
            self.unsupported("piecewise without <otherwise>")
        return self.cases(pieces, otherwise)

    def unsupported(self, tag: str):
        raise DaveMLError(f"{self.where}: MathML element <{tag}> is not supported")


class _Translator(_Walker):
    def __init__(self, properties: Mapping[str, str], where: str) -> None:
        super().__init__(where)
        self.properties = properties

    def number(self, value: float) -> ET.Element:
        return _element("value", repr(value))

    def symbol(self, name: str) -> ET.Element:
        if name not in self.properties:
            raise DaveMLError(f"{self.where}: MathML <ci>{name}</ci> names no variable of the file")
        return _element("property", self.properties[name])

    def operation(self, tag: str, children: list[ET.Element]) -> ET.Element:
        element = ET.Element(tag)
        element.extend(children)
        return element

    def cases(self, pieces, otherwise) -> ET.Element:
        result = self.node(otherwise)
        for value, condition in reversed(pieces):
            ifthen = ET.Element("ifthen")
            ifthen.extend([self.node(condition), self.node(value), result])
            result = ifthen
        return result


class _Evaluator(_Walker):
    def __init__(self, values: Mapping[str, float], where: str) -> None:
        super().__init__(where)
        self.values = values

    def number(self, value: float) -> float:
        return value

    def symbol(self, name: str) -> float:
        if name not in self.values:
            raise DaveMLError(f"{self.where}: MathML <ci>{name}</ci> has no value here")
        return self.values[name]

    def operation(self, tag: str, children: list[float]) -> float:
        function: Callable[..., float] = _PYTHON[tag]
        return float(function(*children))

    def cases(self, pieces, otherwise) -> float:
        for value, condition in pieces:
            if self.node(condition):
                return self.node(value)
        return self.node(otherwise)


def _only_child(math_element: ET.Element, where: str) -> ET.Element:
    if len(math_element) != 1:
        raise DaveMLError(f"{where}: <math> must hold exactly one expression, found {len(math_element)}")
    return math_element[0]


def _number(element: ET.Element, where: str) -> float:
    kind = element.get("type", "real")
    text = "".join(element.itertext()).strip()
    if kind not in ("real", "integer"):
        raise DaveMLError(f"{where}: MathML <cn type={kind!r}> is not supported (expected real or integer)")
    try:
        return float(text)
    except ValueError:
        raise DaveMLError(f"{where}: MathML <cn>{text}</cn> is not a number") from None


def _element(tag: str, text: str) -> ET.Element:
    element = ET.Element(tag)
    element.text = text
    return element


def local_name(element: ET.Element) -> str:
    """An element's tag without its namespace (DAVE-ML files come with and without one)."""
    return element.tag.rsplit("}", 1)[-1] if isinstance(element.tag, str) else ""
