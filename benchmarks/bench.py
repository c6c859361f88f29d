"""Run the benchmark suite and print the table of docs/performance.md.

Usage: python benchmarks/bench.py [--json FILE] [--quick]   (same as `uwrctl bench`)
"""

import sys

from uwrctl_pin.cli import main

if __name__ == "__main__":
    raise SystemExit(main(["bench", *sys.argv[1:]]))
