import os
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
MODELS = os.path.join(ROOT, "models")
# the corpus sits in ../shared beside the checkout (or two levels up, beside a worktree directory)
SHARED_CORPUS = next((p for p in (os.path.join(os.path.dirname(ROOT), "shared", "corpus", "example-parallel-robots"),
                                  os.path.join(os.path.dirname(os.path.dirname(ROOT)), "shared", "corpus",
                                               "example-parallel-robots")) if os.path.isdir(p)),
                     os.path.join(os.path.dirname(ROOT), "shared", "corpus", "example-parallel-robots"))


@pytest.fixture
def models_dir():
    return MODELS
