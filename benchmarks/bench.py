"""Benchmark entry point: ``python benchmarks/bench.py [--steps N --repeats R --long]``
(same as ``bulletrov bench``)."""

import sys

from bulletrov.cli import main

sys.exit(main(["bench", *sys.argv[1:]]))
