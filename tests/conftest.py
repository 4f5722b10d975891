"""Fixtures shared by the test suite."""

import pytest
from fapf_testing import run_cli


@pytest.fixture
def cli():
    return run_cli
