"""The documented Python API: ``sortie``'s names resolve to what the submodules define."""

from __future__ import annotations

import importlib
import inspect

import pytest

import sortie
import sortie.errors


@pytest.mark.parametrize("name", sorted(set(sortie.__all__) - {"__version__"}))
def test_every_public_name_resolves(name):
    value = getattr(sortie, name)
    module = importlib.import_module(value.__module__)
    assert getattr(module, name) is value


def test_every_error_class_is_exported():
    errors = {name for name, value in inspect.getmembers(sortie.errors, inspect.isclass)
              if issubclass(value, sortie.errors.SortieError)}
    assert errors <= set(sortie.__all__)
    assert all(issubclass(getattr(sortie, name), sortie.SortieError) for name in errors)


def test_an_unknown_name_is_an_attribute_error():
    with pytest.raises(AttributeError, match="no attribute 'fly'"):
        sortie.fly  # noqa: B018
