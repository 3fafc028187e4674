"""argparse types of the package's commands: numbers checked as they are parsed."""
import argparse
import math
from typing import Callable


def positive_number(text: str) -> float:
    """An argparse type: a finite number above 0 (a rate of 0 divides, inf never ends)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError('not a number: %r' % text) from None
    if not (value > 0.0 and math.isfinite(value)):
        raise argparse.ArgumentTypeError('must be a positive number (finite, above 0), got %s'
                                         % text)
    return value


def whole_number(minimum: int) -> Callable[[str], int]:
    """Return an argparse type: a whole number of at least ``minimum``."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError('not a whole number: %r' % text) from None
        if value < minimum:
            raise argparse.ArgumentTypeError('must be %d or more, got %d' % (minimum, value))
        return value
    return parse
