#!/usr/bin/env python3
"""Integrates 1 over the domain of a .nefem.h5 file from its precomputed element rules.

    integrate_one.py FILE.nefem.h5 [ORDER]

The rules are stored by `nefem mesh ... --order Q` (layout: docs/FORMAT.md, "/rules"): the
weights of the order-Q element rules are physical volume measures on the exact geometry, so
their sum is the domain's volume, which the file also records (/reference@volume). ORDER picks
a stored order (default: the highest). Without stored rules, re-mesh with --order Q, or use the
C++ example (examples/cpp), which builds them with nefem::quad::ElementRules.
Needs h5py (Debian: python3-h5py). Prints "key: value" lines like the C++ example.
"""
import math
import sys

import h5py


def main(argv):
    if len(argv) not in (2, 3):
        print(f"usage: {argv[0]} FILE.nefem.h5 [ORDER]", file=sys.stderr)
        return 2
    path = argv[1]
    want = int(argv[2]) if len(argv) == 3 else None
    with h5py.File(path, "r") as f:
        if f.attrs.get("format") not in (b"nefem", "nefem") or int(f.attrs["version"]) not in (1, 2, 3):
            print(f"{path}: not a .nefem.h5 file of format version 1 to 3", file=sys.stderr)
            return 3
        orders = [int(q) for q in f["rules/orders"][:]]
        if not orders or (want is not None and want not in orders):
            print(f"{path}: no precomputed rules of order {want if want else '>= 1'} (stored: {orders}); "
                  "re-mesh with `nefem mesh ... --order Q`", file=sys.stderr)
            return 3
        q = want if want is not None else max(orders)
        g = f[f"rules/order_{q}"]
        weights = g["element_weights"][:]
        offsets = g["element_offsets"][:]
        tets = f["mesh/tets"].shape[0]
        assert offsets.shape == (tets + 1,) and offsets[-1] == weights.shape[0]
        volume = math.fsum(float(w) for w in weights)
        reference = float(f["reference"].attrs["volume"])
    print(f"file: {path}")
    print(f"tets: {tets}")
    print(f"rules: precomputed order {q}, {weights.shape[0]} points")
    print(f"volume: {volume:.17g}")
    print(f"reference_volume: {reference:.17g}")
    if reference > 0:
        print(f"rel_error: {abs(volume - reference) / reference:.3g}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
