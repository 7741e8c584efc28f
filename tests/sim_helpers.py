"""Engine probes shared by the simulation tests (not a conftest: tests/engine has one)."""

from __future__ import annotations

import functools
import subprocess


@functools.lru_cache(maxsize=1)
def engine_styles() -> tuple[str | None, str]:
    """(engine path or None, its `-h` text)."""
    from shearbox.engines.lammps import LAMMPS

    try:
        exe = LAMMPS.executable()
    except FileNotFoundError:
        return None, ""
    if not exe.exists():
        return None, ""
    try:
        out = subprocess.run([str(exe), "-h", "-log", "none"], capture_output=True, text=True, timeout=60,
                             stdin=subprocess.DEVNULL).stdout
    except (OSError, subprocess.SubprocessError):
        return None, ""
    return str(exe), out


PROBE = """units si
dimension 2
boundary f f p
atom_style sphere
region box block 0 1 0 1 -0.5 0.5
create_box 1 box
comm_modify vel yes
pair_style {style} {args}
"""
PROBE_ARGS = {"gran/distance": "1e8 2.5e7 0.2 0.2 0.5"}


@functools.lru_cache(maxsize=None)
def engine_has_pair(style: str) -> bool:
    """Whether the engine accepts ``pair_style STYLE`` (custom styles registered by the
    lmp_shearbox driver do not appear in ``-h``, so this asks the engine itself)."""
    exe, text = engine_styles()
    if exe is None:
        return False
    if style in text.split():
        return True
    deck = PROBE.format(style=style, args=PROBE_ARGS.get(style, ""))
    try:
        out = subprocess.run([exe, "-log", "none", "-nocite"], input=deck, capture_output=True,
                             text=True, timeout=60)
    except (OSError, subprocess.SubprocessError):
        return False
    return "Unrecognized pair style" not in out.stdout + out.stderr and out.returncode == 0
