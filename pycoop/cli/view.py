"""``pycoop view RUN_DIR [--port P] [--no-browser] [--save FILE] [--scenario SCENARIO]``.

Serves the 3-D replay of a run folder (:mod:`pycoop.viewer`) at ``http://127.0.0.1:P/`` (loopback
only) until interrupted, or with ``--save FILE`` writes the self-contained replay (``.html`` or
``.viser``) and exits. Needs the optional extra: ``pip install "pycoop[view]"``.
"""
import sys
import time
import webbrowser

__all__ = ["register", "run", "serve_until_interrupted", "require_viewer", "HINT"]

HINT = 'the viewer needs viser: pip install "pycoop[view]"'


def register(sub):
    """Add the ``view`` command to ``sub`` (from ``parser.add_subparsers()``)."""
    p = sub.add_parser("view", help="replay a run in 3-D in a browser (or save the replay as a file)",
                       description="Replay a run folder written by 'pycoop simulate --out DIR' in a browser: "
                                   "the arms (URDF meshes where the files have them), the object, frames, "
                                   "gravity, paths, wrench arrows, a time slider and the error plots. "
                                   'Needs pip install "pycoop[view]".')
    p.add_argument("run_dir", metavar="RUN_DIR", help="the --out folder of pycoop simulate")
    add_view_arguments(p)
    p.add_argument("--save", metavar="FILE", default=None,
                   help="write the self-contained replay (FILE.html opens in any browser without pycoop; "
                        "FILE.viser is viser's recording) and exit")
    p.add_argument("--scenario", default=None,
                   help="the run's scenario file or built-in name (for folders without scenario.toml)")
    p.set_defaults(run=run)


def add_view_arguments(parser):
    """``--port`` and ``--no-browser`` (shared with ``simulate --view``)."""
    parser.add_argument("--port", type=int, default=8080,
                        help="port of the viewer on 127.0.0.1 (default 8080; the next free one if taken; 0: any)")
    parser.add_argument("--no-browser", action="store_true", help="do not open a browser tab")


def require_viewer():
    """The :mod:`pycoop.viewer` module, or RuntimeError saying which extra to install."""
    try:
        import viser  # noqa: F401
    except ImportError:
        raise RuntimeError(HINT) from None
    from .. import viewer
    return viewer


def _check_port(port):
    if not 0 <= port <= 65535:
        raise ValueError(f"--port {port}: expected 0 (any free port) to 65535")


def serve_until_interrupted(run_dir, port=8080, browser=True, scenario=None):
    """Serve the viewer of ``run_dir`` until Ctrl-C; returns 0."""
    _check_port(port)
    viewer = require_viewer()
    replay = viewer.serve(run_dir, port=port, scenario=scenario)
    url = f"http://127.0.0.1:{replay.server.get_port()}/"
    print(f"viewer of {run_dir} at {url} (Ctrl-C stops it)", flush=True)
    if browser:
        webbrowser.open(url)
    try:
        while True:
            time.sleep(3600)
    except KeyboardInterrupt:
        print("stopped", file=sys.stderr)
    finally:
        replay.stop()
    return 0


def run(args):
    """Serve the viewer, or write ``--save FILE``; returns 0."""
    if args.save is not None:
        viewer = require_viewer()
        print(f"wrote {viewer.save(args.run_dir, args.save, scenario=args.scenario)}")
        return 0
    return serve_until_interrupted(args.run_dir, args.port, not args.no_browser, args.scenario)
