"""The docstring examples of the foundation modules run and print what they say."""
from __future__ import annotations

import doctest
import importlib

import pytest

MODULES = ["pinlocal.screws", "pinlocal.expansion", "pinlocal.expr", "pinlocal.mechanism", "pinlocal.reference",
           "pinlocal.linalg", "pinlocal.tolerances", "pinlocal.scan.api",
           "pinlocal.validate", "pinlocal.budget"]


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0
    assert result.attempted > 0
