"""argparse types for the numbers on owmr's command lines: finite, or a usage error.

Python's float() reads "nan", "inf" and "1e999" as numbers, and a NaN compares
false with every bound: a check written ``v > 0`` refuses it by luck, one
written ``min(hi, max(lo, v))`` turns it into a bound (a NaN heading became pi
that way). Every subcommand that takes a float on its command line uses one of
these types, so NaN and infinity end as argparse's ``error: argument X: ...``
with exit status 2, like any other malformed number.
"""

import argparse
import math


def finite_float(text):
    """argparse type: a finite number."""
    try:
        value = float(text)
    except (TypeError, ValueError):
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be a finite number, got {text!r}")
    return value


def positive_float(text):
    """argparse type: a finite number > 0."""
    value = finite_float(text)
    if not value > 0:
        raise argparse.ArgumentTypeError(f"must be > 0, got {text!r}")
    return value
