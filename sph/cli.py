"""Command line: ``python -m sph run | params | schema | bench | export``."""
from __future__ import annotations

import argparse
import json
import math
import os
import signal
import sys
import time
import warnings
from pathlib import Path

import yaml

from . import bench
from .params import (ParameterError, ParameterWarning, describe, json_schema,
                     validate)


class ProgressPrinter:
    """Percent, simulated time and ETA on stderr, at most every ``every`` seconds."""

    def __init__(self, every: float = 5.0, stream=sys.stderr):
        self.every, self.stream = every, stream
        self.start = self.last = time.monotonic()

    def __call__(self, t, t_end, step, steps):
        now = time.monotonic()
        if now - self.last < self.every and step < steps:
            return
        self.last = now
        fraction = step / steps if steps else 1.0
        eta = (now - self.start) * (1 - fraction) / fraction if fraction > 0 else float("nan")
        print(f"[sph] {100 * fraction:5.1f} %  t = {t:.4g} / {t_end:.4g} s  step {step}/{steps}"
              f"  elapsed {now - self.start:.0f} s  ETA {eta:.0f} s", file=self.stream, flush=True)


def parse_value(text: str):
    """YAML scalar, except that 1e-6 is a number (YAML 1.1 would read a string)."""
    value = yaml.safe_load(text) if text.strip() else None
    if isinstance(value, str):
        try:
            return float(value)
        except ValueError:
            pass
    return value


def parse_assignments(items: list[str]) -> dict:
    values = {}
    for item in items:
        if "=" not in item:
            raise ParameterError("--set", item, "key=value")
        key, text = item.split("=", 1)
        values[key.strip()] = parse_value(text)
    return values


class DuplicateKeyError(yaml.constructor.ConstructorError):
    """A key given twice in one YAML mapping; ``key``, ``lines`` (first, again)."""

    def __init__(self, key, lines, node_mark, key_mark):
        self.key, self.lines = key, lines
        super().__init__("while constructing a mapping", node_mark,
                         f"key {key!r} appears twice (lines {lines[0]} and {lines[1]})",
                         key_mark)


class _UniqueKeyLoader(yaml.SafeLoader):
    """yaml.SafeLoader that refuses a key given twice in one mapping (PyYAML keeps the
    last value without a word). A key that overrides one merged in with ``<<`` is fine."""

    def construct_mapping(self, node, deep=False):
        if isinstance(node, yaml.MappingNode):
            first = {}
            for key_node, _ in node.value:
                if key_node.tag == "tag:yaml.org,2002:merge":
                    continue
                key = self.construct_object(key_node, deep=True)
                line = key_node.start_mark.line + 1
                try:
                    if key in first:
                        raise DuplicateKeyError(key, (first[key], line), node.start_mark,
                                                key_node.start_mark)
                    first[key] = line
                except TypeError:  # an unhashable key: PyYAML's own error follows
                    pass
        return super().construct_mapping(node, deep)


def safe_load_unique(text: str):
    """yaml.safe_load, except that a key twice in one mapping raises DuplicateKeyError."""
    return yaml.load(text, Loader=_UniqueKeyLoader)  # noqa: S506 - a SafeLoader


def load_params(path: str | None, assignments: list[str]) -> dict:
    params = {}
    if path:
        try:
            loaded = safe_load_unique(Path(path).read_text()) or {}
        except OSError as error:
            raise ParameterError("--params", path, f"a readable YAML file ({error.strerror})"
                                 ) from None
        except DuplicateKeyError as error:
            raise ParameterError("--params", path, f"a YAML file that sets each parameter "
                                 f"once: {error.key!r} is set at lines {error.lines[0]} and "
                                 f"{error.lines[1]}") from None
        except yaml.YAMLError as error:
            raise ParameterError("--params", path, f"valid YAML; {_yaml_problem(error)}"
                                 ) from None
        if not isinstance(loaded, dict):
            raise ParameterError("--params", path, "a YAML mapping of parameter: value")
        params.update(loaded)
    params.update(parse_assignments(assignments))
    return params


def _yaml_problem(error: yaml.YAMLError) -> str:
    mark = getattr(error, "problem_mark", None)
    where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
    return f"{getattr(error, 'problem', None) or 'syntax error'}{where}"


class Interrupted(SystemExit):
    """Raised by the SIGTERM/SIGINT handler: unwinds (running every cleanup) and
    exits with 128 + the signal number, as a shell reports a signal."""

    def __init__(self, signum: int):
        self.signum = signum
        super().__init__(128 + signum)


def _raise_interrupted(signum, frame):
    # the first signal starts the orderly exit; more of them (Ctrl-C pressed again,
    # a scheduler repeating SIGTERM) must not cut the cleanup short
    for sig in (signal.SIGTERM, signal.SIGINT):
        signal.signal(sig, signal.SIG_IGN)
    raise Interrupted(signum)


def command_run(args) -> int:
    from . import io

    for sig in (signal.SIGTERM, signal.SIGINT):
        signal.signal(sig, _raise_interrupted)
    try:
        io.check_output_path(args.out)
        params = load_params(args.params, args.set)
        validate(params)  # the solver (numba) is imported only for a valid case
        from . import budget, plan, run
        info = budget.check_feasible(plan(params))
    except ParameterError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    p = info["params"]
    print(f"[sph] {p['scene']} kernel={p['kernel']} fluid={info['fluid_particles']} "
          f"wall={info['wall_particles']} dt={info['dt']:.3g} s steps={info['steps']}",
          file=sys.stderr, flush=True)
    with warnings.catch_warnings():  # run() warns of threads beyond the cores, a high Mach number
        warnings.showwarning = _show_parameter_warning
        ds = run(params, progress=None if args.quiet else ProgressPrinter(args.progress_seconds))
    io.write_dataset(ds, args.out)
    print(f"[sph] {ds.attrs['status']} in {ds.attrs['wall_seconds']:.1f} s -> {args.out}"
          + (f" ({ds.attrs['divergence_reason']} at t = {ds.attrs['divergence_time']:.4g} s)"
             if ds.attrs["status"] == "diverged" else "")
          + (f" (particles clumped from t = {ds.attrs['clumping_time']:.4g} s: the closest two "
             f"came to {ds.attrs['closest_pair_spacing_min']:.2f} dx)"
             if math.isfinite(ds.attrs["clumping_time"]) else ""), file=sys.stderr)
    return 0


def _show_parameter_warning(message, category, *args, _shown=warnings.showwarning, **kwargs):
    """A ParameterWarning as one line, ``warning: ...``; others as Python shows them."""
    if issubclass(category, ParameterWarning):
        print(f"warning: {message}", file=sys.stderr, flush=True)
    else:
        _shown(message, category, *args, **kwargs)


def command_params(args) -> int:
    print(describe())
    return 0


def command_schema(args) -> int:
    print(json.dumps(json_schema(), indent=2))
    return 0


def command_bench(args) -> int:
    from .bench import PEER, benchmark, peer, time_to_error

    if args.time_to_error:
        print(f"whole runs, {args.threads} thread(s), median of {args.repeats}, explicit "
              "against the default viscous integrator:")
        for row in time_to_error(threads=args.threads, repeats=args.repeats):
            explicit, auto = row["explicit"], row["auto"]
            print(f"  {row['case']}: explicit {explicit['seconds']:.3g} s "
                  f"({explicit['steps']} steps, error_l2 {explicit['error_l2']:.4g}) | auto = "
                  f"{auto['applied']} {auto['seconds']:.3g} s ({auto['steps']} steps, error_l2 "
                  f"{auto['error_l2']:.4g}) | {explicit['seconds'] / auto['seconds']:.3g}x less "
                  f"time, error x {auto['error_l2'] / explicit['error_l2']:.4f}", flush=True)
        return 0
    if args.peer:
        print(f"channel (quintic, 0.4 D long) from rest to nu t/d^2 = 2, {args.threads} "
              f"thread(s), median of {args.repeats} whole runs, beside {PEER}:")
        for row in peer(threads=args.threads, integrator=args.integrator,
                        repeats=args.repeats):
            print(f"  {row['particles_across']} across ({row['fluid_particles']} particles, "
                  f"{row['integrator']}, {row['steps']} steps): {row['seconds']:.3g} s, "
                  f"error_l2 {100 * row['error_l2']:.3g} %  |  PySPH {row['peer_seconds']:.3g} s, "
                  f"{100 * row['peer_error_l2']:.3g} %  |  {row['speedup']:.3g}x faster, "
                  f"{1 / row['error_ratio']:.3g}x smaller error")
        return 0
    for name, value in benchmark(threads=args.threads, repeats=args.repeats, steps=args.steps,
                                 scene=args.scene,
                                 shift_integrator=args.shift_integrator).items():
        print(f"{name}: {value:.6g}" if isinstance(value, float) else f"{name}: {value}")
    return 0


def command_export(args) -> int:
    from .export import ExportError, export_vtu

    try:
        written = export_vtu(args.case, args.vtu)
    except ExportError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    print(f"[sph] wrote {len(written)} files -> {written[-1]}", file=sys.stderr)
    return 0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m sph", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    run_parser = sub.add_parser("run", help="simulate one case and write its netCDF file")
    run_parser.add_argument("--out", required=True, help="output netCDF path")
    run_parser.add_argument("--params", help="YAML file of parameters")
    run_parser.add_argument("--set", action="extend", nargs="+", default=[],
                            metavar="KEY=VALUE", help="set parameters (--set a=1 b=2; "
                            "repeatable; overrides --params)")
    run_parser.add_argument("--quiet", action="store_true", help="no progress lines")
    run_parser.add_argument("--progress-seconds", type=float, default=5.0,
                            help="seconds between progress lines (default 5)")
    run_parser.set_defaults(handler=command_run)
    sub.add_parser("params", help="list every parameter").set_defaults(handler=command_params)
    sub.add_parser("schema", help="JSON schema of the parameters").set_defaults(
        handler=command_schema)
    bench_parser = sub.add_parser("bench", help="time the reference case")
    bench_parser.add_argument("--threads", type=int, default=1)
    bench_parser.add_argument("--repeats", type=int, default=5)
    bench_parser.add_argument("--steps", type=int, default=200, help="steps per repeat")
    bench_parser.add_argument("--scene", default="poiseuille", choices=tuple(bench.REFERENCES),
                              help="reference case of this scene (default poiseuille; the open "
                              "ducts have none: their steps exchange particles)")
    bench_parser.add_argument("--peer", action="store_true", help="whole channel runs at 30 "
                              "and 60 across beside PySPH's stock poiseuille example")
    bench_parser.add_argument("--time-to-error", action="store_true", help="whole runs of "
                              "the channel (80 across) and pipe (40 across) with the explicit "
                              "viscous step and the default")
    bench_parser.add_argument("--shift-integrator", default="euler",
                              choices=("euler", "heun", "none"),
                              help="shift_integrator of the reference case (default euler; "
                              "none: shifting off, so the difference is the shift's cost; "
                              "only the Taylor-Green reference shifts)")
    bench_parser.add_argument("--integrator", default="auto", choices=("auto", "explicit", "rkl2"),
                              help="viscous_integrator of the --peer runs (default auto)")
    bench_parser.set_defaults(handler=command_bench)
    export_parser = sub.add_parser("export", help="particle snapshots as .vtu files for ParaView")
    export_parser.add_argument("case", help="case netCDF file")
    export_parser.add_argument("--vtu", required=True, metavar="DIR",
                               help="directory for the .vtu files and the .pvd time series")
    export_parser.set_defaults(handler=command_export)
    args = parser.parse_args(argv)
    try:
        code = args.handler(args)
        sys.stdout.flush()  # a closed pipe shows here, not at interpreter exit
        return code
    except BrokenPipeError:  # `python -m sph params | head`: the reader left, not an error
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 128 + signal.SIGPIPE
    except Interrupted as stop:
        print(f"error: interrupted by {signal.Signals(stop.signum).name}; the output file "
              "is either as it was before or complete, never partial", file=sys.stderr)
        return stop.code
    except ParameterError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    except Exception as error:  # noqa: BLE001 - the exit status tells the pipeline
        import traceback

        traceback.print_exc()
        print(f"error: internal failure: {error}", file=sys.stderr)
        return 1
