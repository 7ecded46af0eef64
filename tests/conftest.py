"""Shared fixtures: JSBSim instances of the project's aircraft."""

from __future__ import annotations

import pytest

from sortie.runner.flight.fdm import create_fdm


@pytest.fixture
def make_fdm():
    """Factory for JSBSim instances (by aircraft name and integration rate [Hz])."""
    return create_fdm
