"""Shared fixtures: the packaged real days and the paper's parameters."""

import pytest

from hvacil import PAPER, load_default_test_days, load_default_train_days


@pytest.fixture(scope="session")
def train_days():
    return load_default_train_days()


@pytest.fixture(scope="session")
def test_days():
    return load_default_test_days()


@pytest.fixture(scope="session")
def params():
    return PAPER
