"""``taskcentric bedside serve``: the simulated bedside in real time, and its web page.

    taskcentric bedside serve --room bed --person mannequin --port 8765

prints the page's link with the session's token (the first line with ``http://``;
every page opened with it, and each reconnection, uses the same token until the
server stops), then runs until Ctrl-C or SIGTERM, either of which stops every
motion and the server, prints ``stopped: ...`` and exits 0. TOC's lookup
for a task is built the first time the task is started (the page shows its
progress) and cached; ``--budget quick`` (the default) builds in seconds to a
minute, ``paper`` in minutes.
"""

from __future__ import annotations

import argparse
from typing import Any

from taskcentric import cli_args as ca


def add_serve_parser(sub: Any) -> None:
    """Add ``serve`` to the ``bedside`` subcommands."""
    s = sub.add_parser("serve", help="the simulated bedside in real time, with its web page")
    s.add_argument("--room", default="bed", help="a room with the robotic bed (bed, "
                   "bedroom_home, or a room file)")
    who = s.add_mutually_exclusive_group()
    who.add_argument("--person", default=None, help="built-in person (default: mannequin)")
    who.add_argument("--person-file", type=ca.path_arg, help="a person file instead")
    s.add_argument("--host", default="127.0.0.1",
                   help="address to listen on (default 127.0.0.1; ::1 for IPv6 loopback; "
                   "another needs --allow-remote)")
    s.add_argument("--port", type=ca.int_in(0, 65535, "a port number"), default=8765,
                   help="TCP port (default 8765; 0 picks a free one)")
    s.add_argument("--allow-remote", action="store_true",
                   help="allow a --host other than loopback (prints a warning: the link's "
                        "token is then the only protection)")
    s.add_argument("--budget", choices=("quick", "paper"), default="quick",
                   help="budget of a task's TOC lookup when it is first built (quick: "
                        "default, seconds to a minute; paper: minutes)")
    s.add_argument("--workers", type=ca.workers_arg, default=1,
                   help="processes for building a lookup (default 1)")
    s.add_argument("--speed", type=ca.float_in(0.1, 20.0, "a speed factor"), default=1.0,
                   help="simulated seconds per wall second (default 1: real time)")
    s.add_argument("--camera-fps", type=ca.float_in(0.0, 30.0, "frames a second"),
                   default=10.0, help="head camera frames a second (default 10; 0: none)")
    s.add_argument("--seed", type=ca.seed_arg, default=0,
                   help="seed of the sensors' noise [0, 2**32-1]")
    s.set_defaults(func=cmd_serve)


def cmd_serve(args: argparse.Namespace) -> int:
    from taskcentric.bedside.run import RunSpec, check_spec
    from taskcentric.bedside.web.runner import BedsideRunner
    from taskcentric.bedside.web.server import LOOPBACK, _require_fastapi, serve
    from taskcentric.errors import InvalidInputError

    _require_fastapi()
    if args.host not in LOOPBACK and not args.allow_remote:
        raise InvalidInputError("--host", args.host, "127.0.0.1 or localhost (another host "
                                "needs --allow-remote: anyone who reaches it with the link "
                                "can move the robot)")
    person = args.person_file or args.person or "mannequin"
    check_spec(RunSpec(task="feeding", room=args.room, person=person))
    runner = BedsideRunner(args.room, person, budget=args.budget, workers=args.workers,
                           seed=args.seed, speed=args.speed, camera_fps=args.camera_fps)
    return serve(runner, host=args.host, port=args.port, allow_remote=args.allow_remote)
