#!/usr/bin/env python3
"""Compares two CSV files cell by cell as values: the same header, the same number of
rows and columns, and every cell either the same text or two numbers with the same bits
(so `0` equals `0.0` and `-6.938893903907228e-15` equals its long decimal form, while a
one-ulp change, or -0 against +0, still differs). Exit 0 when equal, 1 otherwise, with
the first differing cell on stdout.

Usage: compare_csv_values.py OLD NEW
"""
import csv
import struct
import sys


def bits(text):
    try:
        return struct.pack("<d", float(text))
    except ValueError:
        return None


def main(old, new):
    with open(old, newline="") as a, open(new, newline="") as b:
        rows_a, rows_b = list(csv.reader(a)), list(csv.reader(b))
    if len(rows_a) != len(rows_b):
        print(f"{len(rows_a)} rows against {len(rows_b)}")
        return 1
    if rows_a and rows_a[0] != rows_b[0]:
        print("the headers differ")
        return 1
    header = rows_a[0] if rows_a else []
    for line, (ra, rb) in enumerate(zip(rows_a, rows_b), 1):
        if len(ra) != len(rb):
            print(f"line {line}: {len(ra)} cells against {len(rb)}")
            return 1
        for k, (x, y) in enumerate(zip(ra, rb)):
            if x == y:
                continue
            bx, by = bits(x), bits(y)
            if bx is None or bx != by:
                name = header[k] if k < len(header) else k
                print(f"line {line}, column {name}: {x} against {y}")
                return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], sys.argv[2]))
