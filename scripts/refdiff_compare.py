#!/usr/bin/env python3
"""Compares two reference sets (scripts/refdiff.sh make) file by file.

Every file must exist on both sides and match byte for byte, except:
- JSON: keys named `wall_seconds` are dropped, and the set's own root
  path (as the sweep writes it into run.json and sweep.json) is replaced
  by a placeholder;
- CSV: a `wall_seconds` column, and aggregate.csv's `wall_seconds_*`
  columns, are blanked.
Prints one line per difference and a closing count; exit 1 if any.
"""
import csv
import io
import json
import sys
from pathlib import Path

WALL = {"wall_seconds"}


def drop_wall(value):
    if isinstance(value, dict):
        return {k: drop_wall(v) for k, v in value.items() if k not in WALL}
    if isinstance(value, list):
        return [drop_wall(v) for v in value]
    return value


def normal(path: Path, root: Path):
    data = path.read_bytes()
    if path.suffix == ".json":
        text = data.decode().replace(str(root.resolve()), "<root>")
        return json.dumps(drop_wall(json.loads(text)), sort_keys=True)
    if path.suffix == ".csv":
        rows = list(csv.reader(io.StringIO(data.decode())))
        if rows:
            blank = [i for i, name in enumerate(rows[0]) if name in WALL or name.startswith("wall_seconds_")]
            for row in rows[1:]:
                for i in blank:
                    if i < len(row):
                        row[i] = ""
        return rows
    return data


def main(old: str, new: str) -> int:
    a, b = Path(old), Path(new)
    files_a = {p.relative_to(a) for p in a.rglob("*") if p.is_file()}
    files_b = {p.relative_to(b) for p in b.rglob("*") if p.is_file()}
    bad = 0
    for rel in sorted(files_a ^ files_b):
        side = old if rel in files_a else new
        print(f"only in {side}: {rel}")
        bad += 1
    same = sorted(files_a & files_b)
    for rel in same:
        if normal(a / rel, a) != normal(b / rel, b):
            print(f"differs: {rel}")
            bad += 1
    print(f"{len(same)} files compared, {bad} differences")
    return 1 if bad else 0


if __name__ == "__main__":
    if len(sys.argv) != 3:
        print("usage: refdiff_compare.py OLD NEW", file=sys.stderr)
        sys.exit(2)
    sys.exit(main(sys.argv[1], sys.argv[2]))
