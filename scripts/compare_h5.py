#!/usr/bin/env python3
"""Compare two HDF5 files as hexamap writes them, independently of hexamap's own reader.

Usage: compare_h5.py OLD.h5 NEW.h5 [--ignore-attr NAME]...

Walks both files and requires:
- the same tree: the same groups, datasets and other links under every group;
- per dataset: the same HDF5 datatype (class, size, byte order, string padding and
  character set: H5Tequal), shape and maximum shape, layout, chunk shape, filter pipeline
  (shuffle, deflate and its level, anything else, in order, with their parameters) and
  fill value, and bitwise the same values: floats compare by their bits, so -0.0 differs
  from +0.0, except that any NaN equals any NaN;
- per object (the root group, every group and dataset): the same attribute names and, for
  each attribute, the same datatype, shape and bits, except the attributes named by
  --ignore-attr (run-dependent values such as times; the caller says which).
It does not compare the stored (compressed) bytes of the chunks, nor the file's layout.

Prints one line per difference (at most a few per dataset) and exits 1 when there is any,
0 when the files are the same, 2 when a file cannot be read.
"""
import sys

import h5py
import numpy as np

MAX_REPORTED = 10


def main(argv):
    paths, ignored = [], set()
    args = iter(argv)
    for arg in args:
        if arg == "--ignore-attr":
            ignored.add(next(args))
        else:
            paths.append(arg)
    if len(paths) != 2:
        print(__doc__.strip().splitlines()[2], file=sys.stderr)
        return 2
    try:
        a, b = h5py.File(paths[0], "r"), h5py.File(paths[1], "r")
    except OSError as error:
        print(f"cannot read: {error}")
        return 2
    differences = []
    with a, b:
        compare_object("/", a, b, ignored, differences)
    for line in differences[:MAX_REPORTED]:
        print(line)
    if len(differences) > MAX_REPORTED:
        print(f"... and {len(differences) - MAX_REPORTED} more differences")
    return 1 if differences else 0


def compare_object(name, a, b, ignored, out):
    compare_attributes(name, a, b, ignored, out)
    if isinstance(a, h5py.Group):
        links_a, links_b = set(a.keys()), set(b.keys())
        for missing in sorted(links_a - links_b):
            out.append(f"{join(name, missing)}: only in the old file")
        for extra in sorted(links_b - links_a):
            out.append(f"{join(name, extra)}: only in the new file")
        for child in sorted(links_a & links_b):
            path = join(name, child)
            kind_a = a.get(child, getlink=True).__class__.__name__
            kind_b = b.get(child, getlink=True).__class__.__name__
            if kind_a != kind_b:
                out.append(f"{path}: link {kind_a} vs {kind_b}")
                continue
            if kind_a != "HardLink":
                if a.get(child, getlink=True).__dict__ != b.get(child, getlink=True).__dict__:
                    out.append(f"{path}: link targets differ")
                continue
            ca, cb = a[child], b[child]
            if type(ca) is not type(cb):
                out.append(f"{path}: {type(ca).__name__} vs {type(cb).__name__}")
                continue
            compare_object(path, ca, cb, ignored, out)
    elif isinstance(a, h5py.Dataset):
        compare_dataset(name, a, b, out)
    else:  # a named datatype
        if a.id != b.id and not a.id.equal(b.id):
            out.append(f"{name}: named datatype differs")


def compare_dataset(name, a, b, out):
    checks = [
        ("datatype", lambda d: d.id.get_type()),
        ("shape", lambda d: d.shape),
        ("maxshape", lambda d: d.maxshape),
        ("layout", lambda d: d.id.get_create_plist().get_layout()),
        ("chunks", lambda d: d.chunks),
        ("filters", filters),
        ("fill value", lambda d: bits(np.asarray(d.fillvalue))),
    ]
    for what, get in checks:
        va, vb = get(a), get(b)
        if what == "datatype":
            same = va.equal(vb)
            va, vb = describe_type(va), describe_type(vb)
        else:
            same = va == vb
        if not same:
            out.append(f"{name}: {what} {va} vs {vb}")
            return
    da, db = a[()], b[()]
    if not same_values(da, db):
        where = first_difference(da, db)
        out.append(f"{name}: values differ{where}")


def filters(dataset):
    """The filter pipeline: (id, flags, parameters, name) of each filter, in order."""
    plist = dataset.id.get_create_plist()
    return [plist.get_filter(i) for i in range(plist.get_nfilters())]


def describe_type(tid):
    """Enough of a datatype to say how two differ."""
    words = [type(tid).__name__, f"size {tid.get_size()}"]
    if isinstance(tid, h5py.h5t.TypeStringID):
        words += [f"cset {tid.get_cset()}", f"strpad {tid.get_strpad()}",
                  "variable" if tid.is_variable_str() else "fixed"]
    elif hasattr(tid, "get_order"):
        try:
            words.append(f"order {tid.get_order()}")
        except (ValueError, TypeError):
            pass
    return "(" + ", ".join(words) + ")"


def compare_attributes(name, a, b, ignored, out):
    names_a, names_b = set(a.attrs.keys()), set(b.attrs.keys())
    for missing in sorted(names_a - names_b):
        out.append(f"{name}: attribute {missing} only in the old file")
    for extra in sorted(names_b - names_a):
        out.append(f"{name}: attribute {extra} only in the new file")
    for key in sorted((names_a & names_b) - ignored):
        ta, tb = a.attrs.get_id(key), b.attrs.get_id(key)
        if not ta.get_type().equal(tb.get_type()):
            out.append(f"{name}: attribute {key}: datatype "
                       f"{describe_type(ta.get_type())} vs {describe_type(tb.get_type())}")
        elif ta.shape != tb.shape:
            out.append(f"{name}: attribute {key}: shape {ta.shape} vs {tb.shape}")
        else:
            va, vb = a.attrs[key], b.attrs[key]
            if not same_values(va, vb):
                out.append(f"{name}: attribute {key}: {short(va)} vs {short(vb)}")


def bits(array):
    """The bytes of an array, for exact comparison (objects, e.g. variable strings, by value)."""
    array = np.asarray(array)
    if array.dtype.hasobject:
        return repr(array.tolist())
    return np.ascontiguousarray(array).tobytes()


def float_fields(dtype):
    return dtype.kind == "f" or dtype.kind == "c"


def same_values(a, b):
    """Bitwise equality, NaN equal to any NaN (-0.0 and +0.0 stay different)."""
    a, b = np.asarray(a), np.asarray(b)
    if a.dtype != b.dtype or a.shape != b.shape:
        return False
    if a.dtype.hasobject:
        return bits(a) == bits(b)
    if float_fields(a.dtype) and a.size:
        uint = np.dtype(f"u{a.dtype.itemsize}")
        if a.dtype.kind == "c":
            return same_values(a.real, b.real) and same_values(a.imag, b.imag)
        same_bits = a.view(uint) == b.view(uint)
        both_nan = np.isnan(a) & np.isnan(b)
        return bool(np.all(same_bits | both_nan))
    return bits(a) == bits(b)


def first_difference(a, b):
    a, b = np.asarray(a), np.asarray(b)
    if a.dtype != b.dtype or a.shape != b.shape or a.dtype.hasobject or a.ndim == 0:
        return f": {short(a)} vs {short(b)}"
    flat_a, flat_b = a.reshape(-1), b.reshape(-1)
    if float_fields(a.dtype) and a.dtype.kind == "f":
        uint = np.dtype(f"u{a.dtype.itemsize}")
        differ = ~((flat_a.view(uint) == flat_b.view(uint)) | (np.isnan(flat_a) & np.isnan(flat_b)))
    elif a.dtype.fields is None:
        differ = flat_a != flat_b
    else:
        differ = np.array([bits(x) != bits(y) for x, y in zip(flat_a, flat_b)])
    where = np.flatnonzero(differ)
    if where.size == 0:
        return ""
    i = where[0]
    return (f" at {where.size} of {flat_a.size} elements, first at index {i}: "
            f"{flat_a[i]!r} vs {flat_b[i]!r}")


def short(value, limit=120):
    text = repr(value.tolist() if isinstance(value, np.ndarray) else value)
    return text if len(text) <= limit else text[:limit] + "..."


def join(parent, child):
    return parent.rstrip("/") + "/" + child


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
