"""Soak: the project's Hypothesis fuzz targets, each with many examples (issue 10).

Runs every entry point of the pure layer (RDT server session, TCP framer, CGI and XML parsers,
gauge decoder) and every listener of a real box on 127.0.0.1 (RDT UDP, TCP, HTTP, gauge UDP,
the control endpoint's fault injection) with ``--examples`` examples each (default 10^5), then
prints one row per entry point: examples run, inputs, inputs rejected/dropped and counted,
crashes (must be 0), whether the box still answers a valid request afterwards (must be yes),
and the time taken.

    PYTHONPATH=. .venv/bin/python bench/soak_fuzz.py [--examples 100000] [--only http]

Exit status 1 if any entry point crashed or a box stopped answering.
"""

from __future__ import annotations

import argparse
import logging
import sys
import time
import traceback
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from tests.netbox_server.netbox_fuzz import LIVE_TARGETS  # noqa: E402
from tests.protocol.protocol_fuzz import PURE_TARGETS, run_fuzz  # noqa: E402


def soak(make: Any, examples: int) -> dict[str, Any]:
    target = make()
    live = hasattr(target, "alive")
    crash = ""
    alive: bool | None = None
    t0 = time.perf_counter()
    try:
        if live:
            with target:
                try:
                    run_fuzz(target, examples)
                except Exception as e:  # a failed invariant, after Hypothesis shrank it
                    crash = "".join(traceback.format_exception_only(e)).strip()
                alive = target.alive()
        else:
            try:
                run_fuzz(target, examples)
            except Exception as e:
                crash = "".join(traceback.format_exception_only(e)).strip()
    except Exception as e:  # setup / alive check itself failed
        crash = crash or "".join(traceback.format_exception_only(e)).strip()
        alive = False
    t = target.tally
    return {
        "name": target.name,
        "examples": t.examples,
        "inputs": t.inputs,
        "rejected": t.rejected,
        "crashes": 1 if crash else 0,
        "crash": crash,
        "alive": "-" if alive is None else ("yes" if alive else "NO"),
        "seconds": time.perf_counter() - t0,
        "notes": " ".join(f"{k}={v}" for k, v in sorted(t.notes.items())),
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--examples", type=int, default=100_000, help="examples per entry point")
    p.add_argument("--only", default="", help="run the entry points whose name contains this")
    args = p.parse_args(argv)
    # The box logs one line per refused input (INFO/WARNING); a soak of 10^5 keeps ERROR only.
    logging.basicConfig(level=logging.ERROR, format="%(levelname)s %(name)s %(message)s")
    rows = []
    for make in [*PURE_TARGETS, *LIVE_TARGETS]:
        if args.only and args.only not in getattr(make, "name", ""):
            continue
        row = soak(make, args.examples)
        rows.append(row)
        print(
            f"# {row['name']}: {row['examples']} examples in {row['seconds']:.1f} s",
            file=sys.stderr,
            flush=True,
        )
    head = (
        f"{'entry point':<26} {'examples':>9} {'inputs':>9} {'rejected+counted':>16}"
        f" {'crashes':>7} {'answers after':>13} {'time s':>8}"
    )
    print(head)
    print("-" * len(head))
    for r in rows:
        print(
            f"{r['name']:<26} {r['examples']:>9} {r['inputs']:>9} {r['rejected']:>16}"
            f" {r['crashes']:>7} {r['alive']:>13} {r['seconds']:>8.1f}"
        )
    for r in rows:
        if r["notes"]:
            print(f"  {r['name']}: {r['notes']}")
        if r["crash"]:
            print(f"  CRASH in {r['name']}: {r['crash']}")
    bad = any(r["crashes"] or r["alive"] == "NO" for r in rows)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
