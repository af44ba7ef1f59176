"""Splice the current generated Table 1 (results/tables/table1_scale.md) into README.md between
the markers ``<!-- table1:start -->`` and ``<!-- table1:end -->``, and the time-to-quality
section (results/time-to-quality/readme.md) between ``<!-- time-to-quality:start -->`` and
``<!-- time-to-quality:end -->``, so the README's numbers are never typed by hand.  Run after
`gtspbench report` and `gtspbench time-to-quality`."""
from __future__ import annotations

import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SECTIONS = {"table1": ROOT / "results" / "tables" / "table1_scale.md",
            "time-to-quality": ROOT / "results" / "time-to-quality" / "readme.md"}


def main() -> int:
    readme = ROOT / "README.md"
    text = readme.read_text()
    for name, source in SECTIONS.items():
        start, end = f"<!-- {name}:start -->", f"<!-- {name}:end -->"
        if start not in text or end not in text:
            print(f"README.md has no {start} ... {end} markers", file=sys.stderr)
            return 2
        if not source.exists():
            continue
        body = source.read_text()
        text = re.sub(re.escape(start) + ".*?" + re.escape(end),
                      lambda _, b=body, s=start, e=end: f"{s}\n{b}\n{e}", text, flags=re.S)
    readme.write_text(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
