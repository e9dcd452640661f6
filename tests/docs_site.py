"""The docs site for the tests: where it is built, and its page generator.

The generator (``docs/_ext/fracgrasp_docs.py``) is not an installed module: the
tests load it from its file, once, so that they read the README table and list
notebooks exactly as the site does.
"""

from __future__ import annotations

import importlib.util
import os
import sys
from pathlib import Path
from types import ModuleType

from fracgrasp.core import paths

EXT = paths.ROOT / "docs" / "_ext" / "fracgrasp_docs.py"
SITE = Path(os.environ.get("FRACGRASP_DOCS_SITE", paths.BUILD / "docs"))
"""The docs site ``make docs`` builds (override: ``FRACGRASP_DOCS_SITE``, a site built elsewhere)."""


def generator() -> ModuleType:
    """The ``fracgrasp_docs`` module of the docs build."""
    if "fracgrasp_docs" not in sys.modules:
        spec = importlib.util.spec_from_file_location("fracgrasp_docs", EXT)
        module = importlib.util.module_from_spec(spec)
        sys.modules["fracgrasp_docs"] = module  # dataclasses look their module up there
        spec.loader.exec_module(module)
    return sys.modules["fracgrasp_docs"]
