"""Shared factories for the paper's objects (Table 1): materials and sections.

Small named fixtures; grasp fixtures for the three objects are added by the
modules that need them.
"""

from __future__ import annotations

import pytest
from hypothesis import settings

import fracgrasp as fg

# Property tests run the same examples on every machine (CI included): a
# failure is then reproducible from the commit alone, and a busy 2-core
# machine never turns a slow example into a deadline error.
settings.register_profile("fracgrasp", deadline=None, derandomize=True, print_blob=True)
settings.load_profile("fracgrasp")


@pytest.fixture(scope="session")
def materials():
    """Table 1 materials, keyed 'steel', 'wood', 'tomato'."""
    return fg.load_materials()


@pytest.fixture(scope="session")
def steel(materials):
    """Table 1 Steel: ductile, E = 207 GPa, S_y = 220 MPa."""
    return materials["steel"]


@pytest.fixture(scope="session")
def wood(materials):
    """Table 1 Wood: brittle, E = 8.9 GPa, S_u = 40 MPa."""
    return materials["wood"]


@pytest.fixture(scope="session")
def tomato(materials):
    """Table 1 Tomato stem: brittle, E = 0.7 GPa, S_u = 30 MPa."""
    return materials["tomato"]


@pytest.fixture(scope="session")
def steel_section():
    """Steel round beam, radius 3 mm."""
    return fg.paper_section("steel")


@pytest.fixture(scope="session")
def wood_section():
    """Wood square beam, 7 mm x 7 mm."""
    return fg.paper_section("wood")


@pytest.fixture(scope="session")
def tomato_section():
    """Tomato stem, radius 1.5 mm."""
    return fg.paper_section("tomato")
