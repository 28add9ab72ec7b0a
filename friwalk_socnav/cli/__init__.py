"""Command-line entry points: evaluate, benchmark, replay (argparse, thin shells)."""
