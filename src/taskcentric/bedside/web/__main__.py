"""``python -m taskcentric.bedside.web [options]``: the same as ``taskcentric bedside serve``."""

import sys

from taskcentric.bedside.web.cli import add_serve_parser
from taskcentric.errors import TaskcentricError


def main(argv: list[str] | None = None) -> int:
    from taskcentric.cli import _Parser

    p = _Parser(prog="python -m taskcentric.bedside.web", description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    add_serve_parser(sub)
    try:
        args = p.parse_args(["serve", *(sys.argv[1:] if argv is None else argv)])
    except SystemExit as e:
        return e.code if isinstance(e.code, int) else 2
    try:
        return int(args.func(args) or 0)
    except TaskcentricError as e:
        print(f"taskcentric: error: {str(e).splitlines()[0]}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
