"""Fixtures of the frames tests."""
from __future__ import annotations

import pytest
from frames_fake_ephem import FakeEphemeris


@pytest.fixture
def fake_ephem():
    return FakeEphemeris()
