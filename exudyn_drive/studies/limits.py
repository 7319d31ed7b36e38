"""Resource bounds of the commands: samples, integration steps, the smallest step, cases, memory.

Every command checks its work before allocating anything; each refusal is a `DriveInputError`
naming the option, its value and the limit. The memory estimate is what a run holds at its
peak: the engines' state histories, the derived signals and the written tables, measured per
output sample on the default data (``run`` with t_end 1 s and 3 s at 10 kHz, the increase of
the peak resident memory over the extra 20000 samples: matrix engine 4.7 KiB (120 modes) to
7.3 KiB (full model), Exudyn engine 13.8 KiB) and taken here with a margin of about 1.4.
The memory limit is 80 % of the memory available when the command starts (the smaller of
/proc/meminfo's MemAvailable and the cgroup limit), or ``EXUDYN_DRIVE_MEMORY_LIMIT`` (bytes,
or with a suffix K, M, G) where that is set.
"""
from __future__ import annotations

import math
import os

from ..errors import DriveInputError

MAX_SAMPLES = 1e7  # output samples of one run (t_end x rate)
MAX_STEPS = 1e7  # integration steps of one run of a fixed-step integrator (t_end / h)
MIN_H = 1e-9  # s, the smallest integration step
MAX_CASES = 100_000  # cases of one sweep or map
BYTES_PER_SAMPLE = {"matrix": 10 * 1024, "exudyn": 20 * 1024}
BYTES_PER_STEP = 16  # the implicit solver's step times and torque samples
BASE_BYTES = 300 * 2**20  # the model, its matrices and the libraries
FALLBACK_LIMIT = 4 * 2**30


def _parse_bytes(text: str) -> float | None:
    text = text.strip().upper().removesuffix("B")
    factor = {"K": 2**10, "M": 2**20, "G": 2**30, "T": 2**40}.get(text[-1:], 1)
    try:
        value = float(text[:-1] if factor != 1 else text) * factor
    except ValueError:
        return None
    return value if value > 0 else None


def _available_bytes() -> float | None:
    avail = None
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    avail = float(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        with open("/sys/fs/cgroup/memory.max") as f:
            text = f.read().strip()
        if text.isdigit():
            avail = min(avail or math.inf, float(text))
    except OSError:
        pass
    return avail


def memory_limit() -> tuple[float, str]:
    """(bytes a command may plan to use, where the number comes from)."""
    env = os.environ.get("EXUDYN_DRIVE_MEMORY_LIMIT")
    if env:
        value = _parse_bytes(env)
        if value is None:
            raise DriveInputError(f"EXUDYN_DRIVE_MEMORY_LIMIT = {env!r}: expected a number of bytes, e.g. 8G")
        return value, "EXUDYN_DRIVE_MEMORY_LIMIT"
    avail = _available_bytes()
    if avail is None:
        return FALLBACK_LIMIT, "a fixed limit (the available memory is unknown here)"
    return 0.8 * avail, "80 % of the memory available now"


def gib(n: float) -> str:
    return f"{n / 2**30:.3g} GiB"


def memory_estimate(engine: str, samples: float, steps: float = 0.0) -> float:
    """Peak bytes of one run with ``samples`` output samples (and ``steps`` integration steps)."""
    return BASE_BYTES + BYTES_PER_SAMPLE.get(engine, BYTES_PER_SAMPLE["exudyn"]) * samples + BYTES_PER_STEP * steps


def check_run_resources(engine: str, t_end: float, output_step: float, h: float | None, runs_at_once: int = 1,
                        h_given: bool = True) -> None:
    """Refuse a run (or ``runs_at_once`` runs held together) beyond the samples, steps or memory limits.

    ``h``: the integration step used (None: the exact propagator); ``h_given``: the user chose it
    (otherwise the messages say it is the default)."""
    samples = t_end / output_step + 1
    if samples > MAX_SAMPLES:
        raise DriveInputError(f"option --rate = {1 / output_step:g}: t_end x rate = {samples - 1:.3g} samples, the "
                              f"limit is {MAX_SAMPLES:.0e} samples; lower --rate or --t-end")
    steps = 0.0
    if h is not None:
        opt = f"option --h = {h:g}" if h_given else f"option --h (default {h:g} s)"
        if h < MIN_H:
            raise DriveInputError(f"{opt}: below the smallest time step, the limit is {MIN_H:g} s")
        steps = t_end / h
        if steps > MAX_STEPS:
            raise DriveInputError(f"{opt}: {steps:.3g} integration steps in t_end = {t_end:g} s, the "
                                  f"limit is {MAX_STEPS:.0e} steps (the smallest step for this t_end is "
                                  f"{t_end / MAX_STEPS:.3g} s)")
    need = runs_at_once * memory_estimate(engine, samples, steps)
    limit, source = memory_limit()
    if need > limit:
        raise DriveInputError(f"options --t-end = {t_end:g} and --rate = {1 / output_step:g}: about {gib(need)} of "
                              f"memory for {samples:.3g} output samples ({engine} engine), the limit is {gib(limit)} "
                              f"({source}); lower --t-end or --rate")


def check_cases(n: int, what: str = "the grid") -> None:
    """Refuse a sweep or map of more than `MAX_CASES` cases."""
    if n > MAX_CASES:
        raise DriveInputError(f"options --speed-kmh, --s0 and --phase: {what} has {n} cases, the limit is {MAX_CASES}; "
                              "split it into several sweeps")
