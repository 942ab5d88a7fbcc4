"""Command line: python3 -m chaindyn {upload,simulate,robots} ... (--help for each)."""
from __future__ import annotations

import argparse
import json
import os
import sys

from . import Client, ProblemError


def _common(p):
    p.add_argument("--url", default=argparse.SUPPRESS,
                   help="server URL (default $CHAINDYN_URL or http://127.0.0.1:8080)")
    p.add_argument("--api-key", default=argparse.SUPPRESS,
                   help="API key (default $CHAINDYN_API_KEY; prefer the variable: flags show in ps)")


def _parser():
    top = argparse.ArgumentParser(prog="python3 -m chaindyn", description="chaindyn service client")
    _common(top)
    sub = top.add_subparsers(dest="command", required=True)

    up = sub.add_parser("upload", help="upload a URDF with the meshes it names")
    _common(up)
    up.add_argument("name", help="the robot's name on the server")
    up.add_argument("urdf", help="path to the .urdf file")
    up.add_argument("--package-dir", action="append", default=[], metavar="D",
                    help="a package (or a folder of packages) that package:// URIs name; repeatable")
    up.add_argument("--allow-missing", action="store_true", help="upload even if some meshes are not found")

    sim = sub.add_parser("simulate", help="POST a /simulate request document (JSON file)")
    _common(sim)
    sim.add_argument("request", help="a JSON file holding the /simulate request ('-' for stdin)")
    sim.add_argument("--frames", metavar="DIR", help="save the frames as DIR/frame_00000.png, ...")
    sim.add_argument("--output", "-o", metavar="FILE", help="write the whole answer (JSON) to FILE")

    ls = sub.add_parser("robots", help="list the robots")
    _common(ls)
    return top


def main(argv=None):
    args = _parser().parse_args(argv)
    url = getattr(args, "url", None) or os.environ.get("CHAINDYN_URL") or "http://127.0.0.1:8080"
    key = getattr(args, "api_key", None) or os.environ.get("CHAINDYN_API_KEY") or None
    client = Client(url, api_key=key)
    try:
        if args.command == "upload":
            d = client.upload_robot(args.name, args.urdf, package_dirs=args.package_dir or None,
                                    allow_missing=args.allow_missing)
            print(f"uploaded {d['name']}: {d['dof']} joints, mass {d['mass']:.6g} kg, "
                  f"{len(d.get('meshes', []))} meshes -> {client.url}/robots/{d['name']}")
            for w in d.get("warnings", []):
                print(f"warning: {w if isinstance(w, str) else json.dumps(w)}", file=sys.stderr)
        elif args.command == "simulate":
            text = sys.stdin.read() if args.request == "-" else open(args.request, encoding="utf-8").read()
            sim = client.simulate_request(json.loads(text))
            if args.output:
                with open(args.output, "w", encoding="utf-8") as f:
                    json.dump(sim.doc, f)
            status = "ok" if sim.ok else f"failed ({sim.reason}) at step {sim.failed_step}: {sim.message}"
            print(f"simulation {sim.id}: {len(sim.t)} records, t_end {sim.t[-1]:.6g} s, {status}")
            for w in sim.warnings:
                print(f"warning: {w if isinstance(w, str) else json.dumps(w)}", file=sys.stderr)
            if args.frames:
                paths = sim.save_frames(args.frames)
                print(f"{len(paths)} frames in {args.frames}")
            print(f"view: {sim.view_url}")
            # Exit codes (README, "Command line"): 3 the run stopped early (ok false), 4 it went
            # to the end with warnings about the run (every kind but "robot", the URDF's own).
            if sim.ok is False:
                return 3
            if any(isinstance(w, dict) and w.get("kind") != "robot" for w in sim.warnings):
                return 4
        elif args.command == "robots":
            for r in client.robots():
                print(f"{r['name']:24} {r['dof']:3} joints  {r['source']}")
    except ProblemError as e:
        print(f"chaindyn: {e}", file=sys.stderr)
        return 1
    except ConnectionError as e:
        print(f"chaindyn: cannot reach {client.url}: {e}", file=sys.stderr)
        return 2
    except (OSError, ValueError) as e:
        print(f"chaindyn: {e}", file=sys.stderr)
        return 2
    finally:
        client.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
