#!/usr/bin/python3
"""Exits 0 when two HDF5 stage files hold the same data: every group, dataset
(shape, type, values, NaN equal to NaN) and attribute, except the root
provenance attributes that record paths, the command line and the time."""
import sys

import h5py
import numpy as np

PROVENANCE = {"command_line", "inputs", "history", "created_utc"}


def same_value(a, b):
    a, b = np.asarray(a), np.asarray(b)
    if a.shape != b.shape or a.dtype != b.dtype:
        return False
    if a.dtype.kind == "f":
        return bool(np.array_equal(a, b, equal_nan=True))
    return bool(np.array_equal(a, b))


def compare(path, a, b, problems):
    for key in sorted(set(a.attrs) | set(b.attrs)):
        if path == "/" and key in PROVENANCE:
            continue
        if key not in a.attrs or key not in b.attrs:
            problems.append(f"{path}: attribute {key} in only one file")
        elif not same_value(a.attrs[key], b.attrs[key]):
            problems.append(f"{path}: attribute {key} differs")
    if isinstance(a, h5py.Dataset):
        if not isinstance(b, h5py.Dataset) or not same_value(a[()], b[()]):
            problems.append(f"{path}: dataset differs")
        return
    for key in sorted(set(a) | set(b)):
        child = path.rstrip("/") + "/" + key
        if key not in a or key not in b:
            problems.append(f"{child}: in only one file")
        else:
            compare(child, a[key], b[key], problems)


def main():
    problems = []
    with h5py.File(sys.argv[1], "r") as a, h5py.File(sys.argv[2], "r") as b:
        compare("/", a, b, problems)
    for p in problems[:20]:
        print(p)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
