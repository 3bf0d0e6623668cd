"""Whether a build's optivol binary is older than the sources it is built
from, for the bench scripts: a timing of a stale binary (an experiment built
and reverted without a rebuild, say) is a timing of other code."""
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def stale_sources(binary):
    """The tracked files under src/, include/ and apps/ modified after `binary` was written."""
    built = os.path.getmtime(binary)
    files = subprocess.run(["git", "-C", ROOT, "ls-files", "src", "include", "apps"], capture_output=True,
                           text=True).stdout.split()
    return [f for f in files if os.path.exists(os.path.join(ROOT, f)) and
            os.path.getmtime(os.path.join(ROOT, f)) > built]


def add_stale_option(ap):
    """The scripts' --allow-stale flag (argparse)."""
    ap.add_argument("--allow-stale", action="store_true",
                    help="time the binary even if a tracked source is newer than it (the figures are then another "
                         "build's)")


def require_fresh(binary, allow_stale):
    """Stops the script (exit 2) when `binary` is older than a tracked source, naming the newer ones, unless
    allow_stale (then a warning); returns how many there are."""
    newer = stale_sources(binary)
    if newer:
        what = (f"{binary} is older than {len(newer)} of its sources ({', '.join(newer[:3])}"
                f"{', ...' if len(newer) > 3 else ''}): rebuild it, or the figures are another build's")
        if not allow_stale:
            print(f"error: {what} (--allow-stale to time it anyway)", file=sys.stderr)
            sys.exit(2)
        print(f"warning: {what}", file=sys.stderr)
    return len(newer)
