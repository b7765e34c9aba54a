#!/usr/bin/env python3
"""Compare `nullspace probe FF_VECTORS` with the expected values of a free-floating vectors file.

usage: check_ff_probe.py FF_VECTORS.json PROBE_OUTPUT.json
Every compared quantity must be within 1e-10 relative, entry by entry, with a floor of 1
(|got - expected| / max(|expected|, 1)), as ../shared/vectors/check_probe.py does.  Prints the worst
error per quantity and, last, `N passed, M failed`; exits non-zero on any failure.  Pure Python.
"""
import json
import sys

TOLERANCE = 1e-10
REQUIRED = ("H_b", "H_bm", "J_b", "J_m", "J_g", "base_twist", "ee_twist")
OPTIONAL = ("base_map", "p_e", "R_e", "r_g", "M_total", "link_com_world")


def flat(x):
    if isinstance(x, (list, tuple)):
        for y in x:
            yield from flat(y)
    else:
        yield float(x)


def rel_err(a, b, floor=1.0):
    """Max |a-b| / max(|b|, floor) over matching leaves; inf if missing or shapes differ."""
    if a is None:
        return float("inf")
    try:
        fa, fb = list(flat(a)), list(flat(b))
    except (TypeError, ValueError):
        return float("inf")
    if len(fa) != len(fb):
        return float("inf")
    worst = 0.0
    for x, y in zip(fa, fb):
        if x != x:  # NaN
            return float("inf")
        worst = max(worst, abs(x - y) / max(abs(y), floor))
    return worst


def main():
    if len(sys.argv) != 3:
        print(__doc__)
        sys.exit(2)
    vectors = json.load(open(sys.argv[1]))
    probe = json.load(open(sys.argv[2]))
    got = {str(c["id"]): c.get("outputs", {}) for c in probe.get("cases", [])}
    worst, failures = {}, []
    for case in vectors["cases"]:
        cid, exp = str(case["id"]), case["expected"]
        out = got.get(cid)
        if out is None:
            failures.append(f"case {cid}: missing from the probe output")
            continue
        keys = list(REQUIRED) + [k for k in OPTIONAL if k in exp and k in out]
        for key in keys:
            err = rel_err(out.get(key), exp[key])
            worst[key] = max(worst.get(key, 0.0), err)
            if not err <= TOLERANCE:
                failures.append(f"case {cid}: {key} error {err:.3g} > {TOLERANCE:g}")
    for name in sorted(worst):
        print(f"{name:16s} worst error {worst[name]:.3g}")
    for f in failures[:20]:
        print("FAIL", f)
    n = len(vectors["cases"])
    bad = len({f.split(":")[0] for f in failures})
    print(f"{n - bad} passed, {bad} failed")
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
