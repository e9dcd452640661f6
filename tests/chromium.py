"""Headless Debian Chromium for the browser tests (``tests/test_docs.py``, ``tests/test_lab.py``).

Playwright's own browser download is not possible here (and not needed): the
tests drive the system's Chromium, which ``make test`` installs with apt-get
when it is missing.  They prefer Debian's ``chromium-headless-shell`` (the
headless-only build of the same Chromium, same version and Blink engine, which is
what Playwright itself runs for ``headless=True``): it loads a page of the docs
site in about 0.6x the CPU of the full browser in headless mode (``make
test``'s ~100 pages: ~27 s against ~40 s of CPU).  Without it the full
``chromium`` runs the same checks.  The flags keep Chromium from calling home
(this machine has no network; without them it retries refused connections) and
let it run as root in a container.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

CHROMIUM = Path("/usr/bin/chromium")
HEADLESS_SHELL = Path("/usr/bin/chromium-headless-shell")
"""Debian's ``chromium-headless-shell`` package: preferred when installed."""

FLAGS = (
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--disable-dev-shm-usage",
)


def executable() -> str:
    """Path of the system's headless shell, else its Chromium; fails the test (does not skip it)
    when neither is installed."""
    for path in (HEADLESS_SHELL, CHROMIUM):
        if path.exists():
            return str(path)
    path = shutil.which("chromium-headless-shell") or shutil.which("chromium")
    if not path:
        pytest.fail(
            f"{CHROMIUM} not found: install Debian's chromium "
            "(`apt-get install chromium chromium-headless-shell`; `make test` does it as root)"
        )
    return path


def launch(playwright):
    """A headless Chromium browser from a running ``sync_playwright()``."""
    return playwright.chromium.launch(executable_path=executable(), headless=True, args=FLAGS)
