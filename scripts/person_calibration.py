"""Write docs/person_calibration.md: how far each task goal lies from the skin.

Usage: ``.venv/bin/python scripts/person_calibration.py [--check]``; ``--check``
exits 1 if the committed file differs from what the model gives now.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from taskcentric.models.human.calibration import calibration_report

DOC = Path(__file__).resolve().parents[1] / "docs" / "person_calibration.md"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="compare, do not write")
    args = parser.parse_args()
    text = calibration_report()
    if args.check:
        same = DOC.is_file() and DOC.read_text() == text
        print(f"{DOC}: {'up to date' if same else 'out of date'}")
        return 0 if same else 1
    DOC.write_text(text)
    print(f"wrote {DOC}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
