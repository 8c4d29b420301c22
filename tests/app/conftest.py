"""Fixtures for the dashboard's non-browser tests: a fresh state and a fresh page per test."""

import pytest

from app.dashboard import Dashboard
from app.state import DesignState


@pytest.fixture
def state():
    return DesignState()


@pytest.fixture
def dash():
    d = Dashboard()
    yield d
    d.cleanup()
