"""`shearbox movie DIR --test ID [-o FILE]`: a film of one test's shear (docs/visualise.md)."""

from __future__ import annotations

import argparse
from pathlib import Path


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("run_dir", metavar="DIR", type=Path, help="a run folder")
    parser.add_argument("--test", required=True, metavar="ID",
                        help="the test (its case must have asked for its frames: "
                             "output.visual_tests)")
    parser.add_argument("-o", "--output", type=Path, default=None, metavar="FILE",
                        help="the film, .mp4 (needs ffmpeg; a .gif is written without it) or "
                             ".gif (default DIR/movie_<ID>_<colour>.mp4)")
    parser.add_argument("--colour", choices=("displacement", "rotation"), default="displacement",
                        help="disc colour: horizontal displacement since the start of the "
                             "shear (default) or accumulated rotation")
    parser.add_argument("--fps", type=int, default=25, help="frames per second (default 25)")
    parser.add_argument("--max-frames", type=int, default=None, metavar="N",
                        help="at most N frames, evenly spaced (default: every frame)")
    parser.add_argument("--frame-png", type=Path, default=None, metavar="PNG",
                        help="also save the last frame as this PNG")


def main(args: argparse.Namespace) -> int:
    # lazy: keeps matplotlib out of the parser (shearbox.cli imports every command)
    from shearbox.output import movie

    # bad values and a test without frames are shearbox.errors types: one line
    result = movie.write_movie(args.run_dir, args.test, args.output, colour=args.colour,
                               fps=args.fps, max_frames=args.max_frames)
    if result.note:
        print(result.note)
    print(f"wrote {result.path}: {result.frames} frames, {result.frames / result.fps:.1f} s at "
          f"{result.fps} frames/s, rendered in {result.seconds_to_render:.1f} s")
    if args.frame_png:
        print(f"wrote {movie.save_frame_png(args.run_dir, args.test, args.frame_png, colour=args.colour)}")
    return 0
