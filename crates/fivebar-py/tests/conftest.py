"""Shared fixtures and the hypothesis profile of the suite."""

import os
import subprocess
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, settings

import fivebar

# Derandomized and without an example database: the same cases on every run and machine,
# no files written next to the checkout.
settings.register_profile(
    "fivebar",
    max_examples=200,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.load_profile("fivebar")


def asymmetric_rig() -> fivebar.FiveBar:
    """A rig with l1 != l3, l2 != l4, counterweight, payload, gravity and friction."""
    return fivebar.FiveBar(
        0.18,
        0.27,
        0.22,
        0.24,
        0.10,
        m=(0.35, 0.15, 0.25, 0.22),
        c=(0.08, 0.14, -0.02, 0.10),
        J=(1.1e-3, 0.9e-3, 1.3e-3, 1.0e-3),
        rotor=(2e-4, 1e-4),
        payload=0.1,
        gravity=(0.3, -9.81),
        viscous=(0.01, 0.02),
        coulomb=(0.005, 0.003),
    )


@pytest.fixture(scope="session")
def rig() -> fivebar.FiveBar:
    return fivebar.FiveBar.default()


@pytest.fixture(scope="session")
def asym() -> fivebar.FiveBar:
    return asymmetric_rig()


@pytest.fixture(scope="session", params=["default", "asymmetric"])
def any_rig(request) -> fivebar.FiveBar:
    return fivebar.FiveBar.default() if request.param == "default" else asymmetric_rig()


@pytest.fixture(scope="session")
def circle_points(rig) -> np.ndarray:
    """Points on the paper's circle (well inside the default rig's workspace)."""
    phase = np.linspace(0.0, 2.0 * np.pi, 64, endpoint=False)
    return np.column_stack([0.05 * np.cos(phase), 0.25 + 0.05 * np.sin(phase)])


def reference_path() -> Path:
    """The Rust core's results on the shared cases, as JSON.

    scripts/python-tests.sh writes them before pytest starts and sets FIVEBAR_REFERENCE;
    without it, the Rust test that writes them is run here (it needs cargo).
    """
    given = os.environ.get("FIVEBAR_REFERENCE")
    if given:
        return Path(given)
    root = Path(__file__).resolve().parents[3]
    out = root / "target" / "python-reference.json"
    subprocess.run(
        ["cargo", "test", "--quiet", "-p", "fivebar-py", "--test", "reference_values"],
        cwd=root,
        env={**os.environ, "FIVEBAR_REFERENCE_OUT": str(out)},
        check=True,
    )
    return out
