"""Running ``python -m sph`` from the tests: the checkout's package, and a variant whose
netCDF writes are slowed down and announced, so that a signal can land mid-write."""
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
# Runs the CLI exactly as `python -m sph` does, with each netCDF variable's creation
# slowed down and announced on stderr, so that a signal can be sent while the
# temporary file is open and half written.
SLOW_WRITE = """
import sys, time
import netCDF4
original = netCDF4.Dataset.createVariable
def slow(self, *args, **kwargs):
    print("[test] writing a variable", file=sys.stderr, flush=True)
    time.sleep(0.3)
    return original(self, *args, **kwargs)
netCDF4.Dataset.createVariable = slow
from sph.cli import main
sys.exit(main())
"""


def env():
    return dict(os.environ, PYTHONPATH=os.pathsep.join(
        [str(ROOT), *filter(None, [os.environ.get("PYTHONPATH")])]))


def cli(*args, **kwargs):
    return subprocess.run([sys.executable, "-m", "sph", *args], capture_output=True, text=True,
                          env=env(), timeout=300, **kwargs)
