"""Argument types shared by the command-line tools (argparse `type=` callables)."""
import argparse
import math


def positive_int(text):
    """Parse an integer >= 1 (counts: scenarios, runs, jobs)."""
    return _int_at_least(text, 1)


def non_negative_int(text):
    """Parse an integer >= 0 (random seeds)."""
    return _int_at_least(text, 0)


def _int_at_least(text, low):
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'{text!r} is not an integer') from None
    if value < low:
        raise argparse.ArgumentTypeError(f'{value} must be >= {low}')
    return value


def float_in(low, high, unit, what='value'):
    """Return a parser of a finite float in (low, high] (`unit` and `what` for the message)."""
    def parse(text):
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f'{text!r} is not a number') from None
        if not (math.isfinite(value) and low < value <= high):
            raise argparse.ArgumentTypeError(f'{what} {value} must be in ({low:g}, {high:g}] '
                                             f'{unit}')
        return value
    return parse
