import os
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
MODELS = os.path.join(ROOT, "models")
SHARED_CORPUS = os.path.join(os.path.dirname(ROOT), "shared", "corpus", "example-parallel-robots")


@pytest.fixture
def models_dir():
    return MODELS
