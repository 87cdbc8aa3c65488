"""Medians of repeated timings, the one rule every figure of ``pycoop bench`` is measured by.

These machines are shared and noisy: a figure is the median over ``repeats`` samples, each the mean
over ``number`` calls.
"""
import statistics
import time

__all__ = ["median", "median_ns"]


def median(samples):
    """The median of ``samples`` as a float."""
    return float(statistics.median(samples))


def median_ns(fn, repeats=7, number=200):
    """Median over ``repeats`` samples of the mean ns per call of ``fn()`` over ``number`` calls."""
    samples = []
    for _ in range(int(repeats)):
        start = time.perf_counter_ns()
        for _ in range(number):
            fn()
        samples.append((time.perf_counter_ns() - start) / number)
    return median(samples)
