#!/usr/bin/python3
"""Compare two curio HDF5 files dataset by dataset (bit for bit; NaN equals NaN).

    /usr/bin/python3 scripts/compare_checkpoints.py A.h5 B.h5 [--ignore PREFIX ...]

Prints the datasets only in A, only in B, and those that differ; exits 1 when any differ
(wall-clock datasets: pass --ignore curves/time --ignore meta/wall_s).
"""
import argparse
import sys

import h5py
import numpy as np


def datasets(path):
    out = {}
    with h5py.File(path, "r") as f:
        f.visititems(lambda name, obj: out.__setitem__(name, obj[()]) if isinstance(obj, h5py.Dataset) else None)
    return out


def same(a, b):
    if isinstance(a, np.ndarray) and isinstance(b, np.ndarray):
        return a.dtype == b.dtype and np.array_equal(a, b, equal_nan=a.dtype.kind == "f")
    return type(a) is type(b) and a == b


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("a")
    ap.add_argument("b")
    ap.add_argument("--ignore", action="append", default=[], help="skip datasets whose path starts with this")
    args = ap.parse_args()
    a, b = datasets(args.a), datasets(args.b)
    keep = lambda k: not any(k.startswith(p) for p in args.ignore)
    only_a = sorted(k for k in set(a) - set(b) if keep(k))
    only_b = sorted(k for k in set(b) - set(a) if keep(k))
    differ = sorted(k for k in set(a) & set(b) if keep(k) and not same(a[k], b[k]))
    common = len([k for k in set(a) & set(b) if keep(k)])
    print(f"{common} datasets in both; {common - len(differ)} equal bit for bit")
    print("only in A:", only_a or "none")
    print("only in B:", only_b or "none")
    print("differ:", differ or "none")
    sys.exit(1 if differ else 0)


if __name__ == "__main__":
    main()
