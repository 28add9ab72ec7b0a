"""Argument types shared by the command-line tools (argparse `type=` callables)."""
import argparse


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
