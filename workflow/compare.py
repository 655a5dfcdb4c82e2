"""Compare two study folders: every file byte for byte, but for the fields that measure the run
itself (workflow/timed-fields.json), which are dropped from both first. Exit 1 naming each file
that differs or is in one folder only.

    python3 workflow/compare.py SINGLE MERGED
"""

import json
import os
import sys


def untimed(name, data, fields):
    drop = fields.get(name)
    if not drop:
        return data
    if drop == ["*"]:
        return b""  # drawn from wall times as a whole: compared for its presence only
    lines = data.decode().split("\n")

    def timed(key):
        return key in drop

    if name.endswith(".json"):
        def key(l):
            l = l.lstrip()
            return l[1:].split('":', 1)[0] if l.startswith('"') and '":' in l else None
        keep = [l for l in lines if not (key(l) is not None and timed(key(l)))]
    else:
        header = lines[0].split(",")
        cols = [i for i, h in enumerate(header) if timed(h)]
        keep = [",".join(c for i, c in enumerate(l.split(",")) if i not in cols) for l in lines]
    return "\n".join(keep).encode()


def files(root):
    """Every file under root, as a path relative to it (the vtk/ folder included)."""
    out = []
    for d, _, names in os.walk(root):
        out += [os.path.relpath(os.path.join(d, n), root) for n in names]
    return sorted(out)


def main(a, b):
    here = os.path.dirname(os.path.abspath(__file__))
    with open(os.path.join(here, "timed-fields.json")) as f:
        fields = json.load(f)["fields"]
    la, lb = files(a), files(b)
    bad = [f"{n}: only in {a}" for n in la if n not in lb] + [f"{n}: only in {b}" for n in lb if n not in la]
    same = [n for n in la if n in lb]
    for n in same:
        with open(os.path.join(a, n), "rb") as x, open(os.path.join(b, n), "rb") as y:
            if untimed(n, x.read(), fields) != untimed(n, y.read(), fields):
                bad.append(f"{n}: differs")
    for line in bad:
        print(f"compare: {line}", file=sys.stderr)
    timed = sum(1 for n in same if n in fields)
    print(f"compare: {len(same)} files, {len(same) - timed} byte for byte, {timed} but for their timed fields; "
          f"{len(bad)} differ")
    return 1 if bad else 0


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    sys.exit(main(sys.argv[1], sys.argv[2]))
