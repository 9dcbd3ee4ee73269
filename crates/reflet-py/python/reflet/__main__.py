"""``python -m reflet render SCENE -o OUT [--scheduler tcp://HOST:8786]``: a render on a Dask cluster.

The command line's options (``--spp``, ``--seed``, ``--width``, ``--height``, ``--time-limit``,
``--checkpoint``, ``--checkpoint-every``, ``--resume``, ``--quiet``), its output (PNG in the scene's
display encoding, or EXR) and its checkpoints, which either resumes. Without ``--scheduler`` it starts
a ``LocalCluster`` of ``--workers`` processes on this machine. Exit status: 0, 1 for a bad input, 130
when interrupted (the image of the passes merged is written, as ``reflet render`` does).
"""

from __future__ import annotations

import argparse
import os
import re
import sys
from pathlib import Path

_UNITS = {"ms": 1e-3, "s": 1.0, "sec": 1.0, "m": 60.0, "min": 60.0, "h": 3600.0, "d": 86400.0}


def duration(flag: str, text: str) -> float:
    """``30s``, ``10m``, ``1h30m``, ``500ms`` (the CLI's forms) in seconds."""
    parts = re.findall(r"(\d+(?:\.\d+)?)\s*([a-z]+)", text.strip().lower())
    if not parts or re.sub(r"(\d+(?:\.\d+)?)\s*([a-z]+)", "", text.strip().lower()).strip():
        raise SystemExit(f"{flag} {text}: not a duration (help: write it like 30s, 10m, 1h30m or 500ms)")
    total = 0.0
    for number, unit in parts:
        if unit not in _UNITS:
            raise SystemExit(f"{flag} {text}: unknown unit {unit!r} (help: write it like 30s, 10m, 1h30m or 500ms)")
        total += float(number) * _UNITS[unit]
    return total


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m reflet", description="reflet on a Dask cluster")
    sub = p.add_subparsers(dest="command", required=True)
    r = sub.add_parser("render", help="render a scene on a Dask cluster (byte-identical to `reflet render`)")
    r.add_argument("scene", type=Path, help="the scene file (TOML or JSON)")
    r.add_argument("-o", "--output", type=Path, required=True, help="the image: .png or .exr")
    r.add_argument("--spp", type=int, help="samples per pixel (default: the scene's)")
    r.add_argument("--seed", type=int, help="the seed (default: the scene's)")
    r.add_argument("--width", type=int, help="image width (default: the scene's)")
    r.add_argument("--height", type=int, help="image height (default: the scene's)")
    r.add_argument("--time-limit", help="stop after this long (30s, 10m, 1h30m), with the passes merged")
    r.add_argument("--checkpoint", type=Path, help="save the merged sums here, to resume with --resume")
    r.add_argument("--checkpoint-every", help="how often to save the checkpoint (default 60s)")
    r.add_argument("--resume", type=Path, help="continue the render saved in this checkpoint (CLI's or ours)")
    r.add_argument("--scheduler", help="the Dask scheduler, e.g. tcp://HOST:8786 (default: a LocalCluster here)")
    r.add_argument("--workers", type=int, help="LocalCluster worker processes (default: one per core)")
    r.add_argument("--tasks", type=int, help="how many tasks the passes are split into (default: 4 per thread)")
    r.add_argument("--quiet", action="store_true", help="no progress bar nor summary")
    return p


def _say(args, text: str) -> None:
    if not args.quiet:
        print(f"reflet: {text}", file=sys.stderr)


def render(args) -> int:
    import reflet
    from reflet import distributed

    out = args.output
    if out.suffix.lower() not in (".png", ".exr"):
        print(f"reflet: {out}: unknown image format (help: name the output .png or .exr)", file=sys.stderr)
        return 1
    checkpoint = args.checkpoint or args.resume
    if checkpoint is not None and checkpoint.resolve() == out.resolve():
        print(f"reflet: {checkpoint}: the checkpoint and the image cannot be the same file", file=sys.stderr)
        return 1
    try:
        scene = reflet.load(args.scene)
    except reflet.SceneError as e:
        print(f"reflet: {e}", file=sys.stderr)
        return 1
    if out.resolve() == args.scene.resolve():
        print(f"reflet: {out}: this is the scene file, which reflet does not overwrite", file=sys.stderr)
        return 1
    size = {}
    if args.resume is not None:
        try:
            w, h, _, _, _ = reflet._reflet.checkpoint_header(os.fspath(args.resume))
        except ValueError as e:
            print(f"reflet: {e}", file=sys.stderr)
            return 1
        size = {"render.width": w, "render.height": h}
    if args.width is not None:
        size["render.width"] = args.width
    if args.height is not None:
        size["render.height"] = args.height
    try:
        if size:
            scene.update(size)
    except reflet.SceneError as e:
        print(f"reflet: {e}", file=sys.stderr)
        return 1
    options = dict(
        spp=args.spp,
        seed=args.seed,
        tasks=args.tasks,
        time_limit=duration("--time-limit", args.time_limit) if args.time_limit else None,
        checkpoint=checkpoint,
        checkpoint_every=duration("--checkpoint-every", args.checkpoint_every) if args.checkpoint_every else 60.0,
        resume=args.resume,
        progress=not args.quiet and sys.stderr.isatty(),
    )
    from distributed import Client, LocalCluster

    cluster = None
    if args.scheduler:
        client = Client(args.scheduler)
    else:
        n = args.workers or os.cpu_count() or 1
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None)
        client = Client(cluster)
    status = 0
    try:
        try:
            film = distributed.render_film(scene, client, **options)
            image = film.image() if film.samples else None
            report = film.report
        except reflet.RenderInterrupted as e:
            image, report, status = e.image, e.report, 130
        except (reflet.SceneError, ValueError, OSError) as e:
            print(f"reflet: {e}", file=sys.stderr)
            return 1
        if image is None:
            _say(args, "interrupted before the first passes were merged: nothing written")
            return status or 1
        reflet.write_image(out, image, scene.display if out.suffix.lower() == ".png" else "srgb")
        done, spp = report["samples_per_pixel"], report["spp"]
        line = f"{out}: {done} spp in {report['seconds']:.1f} s, {report['tasks']} tasks"
        if done < spp:
            how = f"resume with --resume {checkpoint}" if checkpoint else "add --checkpoint FILE to be able to resume"
            line += f" ({done} of {spp} spp: {how})"
        if report.get("invalid_samples"):
            line += f"; {report['invalid_samples']} NaN/infinite samples dropped, first at {report['first_invalid_pixel']}"
        _say(args, line)
        return status
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    if args.command == "render":
        try:
            return render(args)
        except KeyboardInterrupt:
            return 130
    return 2


if __name__ == "__main__":
    sys.exit(main())
