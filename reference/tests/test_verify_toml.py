"""The comparison of a case file's `verify` thresholds with a script's values
(reference/verify_toml.py) finds each way they can part."""

import tomllib

import verify_toml as vt


def parsed(text: str) -> list[dict]:
    return tomllib.loads(text)["threshold"]


def test_the_printed_blocks_hold_the_values_and_each_way_of_parting_is_found():
    expected = {("a", 30, "linf_final_pct"): 1.25, ("a", 30, "l2_final_pct"): 0.5}
    text = vt.blocks("threshold", "a", 30, [(k[2], v) for k, v in expected.items()], "x.py")
    assert vt.mismatches(parsed(text), expected) == []
    # another kind, scheme or metric is not this script's
    other = '[[threshold]]\nkind = "regress"\nscheme = "a"\nresolution = 30\nmetric = "linf_final_pct"\nmax = 9.0\n'
    assert vt.mismatches(parsed(text + "\n" + other), expected) == []
    # a bound moved by more than the rounding of 9 decimals
    moved = text.replace("min = 1.249999000", "min = 1.249999100")
    assert len(vt.mismatches(parsed(moved), expected)) == 1
    # one missing, one doubled, one the script does not compute
    one = vt.blocks("threshold", "a", 30, [("linf_final_pct", 1.25)], "x.py")
    assert any("no verify threshold" in p for p in vt.mismatches(parsed(one), expected))
    assert any("two verify" in p for p in vt.mismatches(parsed(text + "\n" + one), expected))
    extra = vt.blocks("threshold", "a", 60, [("linf_final_pct", 1.0)], "x.py")
    assert any("does not compute" in p for p in vt.mismatches(parsed(text + "\n" + extra), expected))
