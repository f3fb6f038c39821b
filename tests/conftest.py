"""Test configuration: the tests' own modules (``reference_model``) are importable from every test."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
