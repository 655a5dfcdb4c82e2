"""Reading the Rust side's case files (``studies/*.toml``) and naming, in a data file's header,
the case-file parameters the data was computed from.

A reference data file carries one comment line per parameter that determines its numbers:

    # param setup.radius = 0.15
    # param materials.water.rho = 1000.0

with the dotted key exactly as in the case file and the value as a TOML scalar (a number as
Python's ``repr`` writes it, so that it reads back as the same double; a string in double
quotes). A file that holds several variants of a case gives each variant's parameters as they
resolve for that variant, each block opened by ``# param variant = "<name>"``. The Rust loader
and ``reference/tests`` compare these lines with the case file, so a case-file change that is
not followed by a regeneration of the data is caught.
"""

from __future__ import annotations

import copy
import difflib
import tomllib
from pathlib import Path

PREFIX = "# param "


def load(path: Path | str) -> dict:
    with Path(path).open("rb") as f:
        return tomllib.load(f)


def resolve(doc: dict, variant: str | None) -> dict:
    """The case file with ``[variants.<variant>]`` applied by the rules of the Rust side's
    ``src/variant.rs``, without the ``variants`` table: each key is a dotted path into the file
    (a quoted dotted key, TOML's own dotted key and a sub-table are the same); a value replaces
    the base's; a table merges key by key into the base's, except a ``reference`` table, which
    replaces it whole; a list replaces the base's."""
    out = copy.deepcopy(doc)
    variants = out.pop("variants", {})
    if variant is None:
        return out
    if variant not in variants:
        raise KeyError(f"no variant `{variant}` (variants: {', '.join(variants)})")
    for dotted, value in variants[variant].items():
        _set(out, dotted, value, f'variants.{variant}."{dotted}"')
    return out


def _set(table: dict, dotted: str, value, where: str) -> None:
    parts = dotted.split(".")
    t = table
    for i, p in enumerate(parts[:-1]):
        t = t.setdefault(p, {})
        if not isinstance(t, dict):
            raise KeyError(f"{where}: `{'.'.join(parts[: i + 1])}` is not a table")
    last = parts[-1]
    if isinstance(t.get(last), dict) and isinstance(value, dict) and last != "reference":
        for k, v in value.items():
            _set(t[last], k, v, where)
    else:
        t[last] = copy.deepcopy(value)


def get(doc: dict, dotted: str):
    """The value at a dotted key; KeyError naming the key when it is missing."""
    v = doc
    for p in dotted.split("."):
        if not isinstance(v, dict) or p not in v:
            raise KeyError(f"case file has no key `{dotted}`")
        v = v[p]
    return v


def toml_scalar(v) -> str:
    """A TOML scalar that reads back as ``v``: repr() for numbers, a basic string for str."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v)  # also inf, -inf, nan, as TOML writes them
    if isinstance(v, str):
        esc = v.replace("\\", "\\\\").replace('"', '\\"')
        return f'"{esc}"'
    raise TypeError(f"not a TOML scalar: {v!r}")


def param_line(key: str, value) -> str:
    return f"{PREFIX}{key} = {toml_scalar(value)}"


def param_lines(doc: dict, keys) -> list[str]:
    """`# param` lines for the dotted keys, values taken from the (resolved) case file."""
    return [param_line(k, get(doc, k)) for k in keys]


def material_keys(doc: dict, names) -> list[str]:
    """``materials.<name>.rho/k/c`` for the materials used, in the case file's order."""
    mats = doc.get("materials", {})
    used = [m for m in mats if m in set(names)]
    for n in names:
        if n not in mats:
            raise KeyError(f"case file has no [materials.{n}] table")
        if "from" in mats[n]:
            raise ValueError(f"[materials.{n}] takes its numbers from a materials_file; the FEM"
                             " references need rho, k and c in the case file")
    return [f"materials.{m}.{p}" for m in used for p in ("rho", "k", "c")]


def read_param_lines(path: Path | str) -> list[str]:
    """The `# param` lines of a data file's header, in order."""
    out = []
    with Path(path).open(encoding="utf-8") as f:
        for line in f:
            if not line.startswith("#"):
                break
            if line.startswith(PREFIX):
                out.append(line.rstrip("\n"))
    return out



def header_mismatch(expected: list[str], data_path: Path | str) -> list[str]:
    """How the `# param` lines of a committed data file differ from those a script would write
    now (``expected``), as diff lines ("-" in the file, "+" from the case file); empty when they
    agree. Order matters: a variant's block is the lines after its ``variant`` line."""
    have = read_param_lines(data_path)
    if have == expected:
        return []
    diff = difflib.unified_diff(have, expected, f"{data_path}", "case file", lineterm="", n=0)
    return [d for d in diff if d[:1] in "+-" and not d.startswith(("---", "+++"))] or [
        f"{data_path}: `# param` lines differ"]
