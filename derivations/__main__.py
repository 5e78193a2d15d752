"""``python -m derivations``: re-derive, print the verdict table, regenerate code.

Sub-commands:

* (none)            verdict table as Markdown, then regenerate generated code
* ``--json``        verdicts as a JSON array (no code generation)
* ``eliminate ...`` the λ eliminant of one instance (see ``derivations.eliminate_cli``)
"""

from __future__ import annotations

import argparse
import json
import os
import sys


def main(argv: list[str] | None = None) -> int:
    """Run the command of ``argv``; a full disk or a closed pipe on the output ends it with one
    line (or, for a reader that went away, quietly), never with a traceback."""
    for stream in (sys.stdout, sys.stderr):  # a terminal that cannot show λ gets \u03bb
        if hasattr(stream, "reconfigure"):
            stream.reconfigure(errors="backslashreplace")
    try:
        status = _run(list(sys.argv[1:] if argv is None else argv))
        sys.stdout.flush()
        return status
    except BrokenPipeError:  # e.g. `| head -1`: not an error of ours
        _drop_output()
        return 0
    except OSError as exc:
        if exc.filename is not None:
            raise
        _drop_output()
        print(f"error: cannot write the output: {exc.strerror or exc}", file=sys.stderr)
        return 2


def _drop_output() -> None:
    """Point standard output at the null device, so that nothing buffered fails at exit."""
    try:
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):
        pass


def _utf8(stream) -> bool:
    return (getattr(stream, "encoding", None) or "").lower().replace("-", "") == "utf8"


def _run(argv: list[str]) -> int:
    if argv and argv[0] == "eliminate":
        from derivations import eliminate_cli

        return eliminate_cli.main(argv[1:])

    parser = argparse.ArgumentParser(prog="python -m derivations", description=__doc__)
    parser.add_argument("--json", action="store_true", help="print the verdicts as JSON")
    parser.add_argument(
        "--check",
        action="store_true",
        help="do not write generated code; exit 1 if it is out of date",
    )
    args = parser.parse_args(argv)

    from derivations.verdicts import markdown_table, registry

    verdicts = registry()
    if args.json:
        # (\u escapes where the output cannot hold the characters: still the same JSON)
        ascii_only = not _utf8(sys.stdout)
        print(json.dumps([v.as_json() for v in verdicts], indent=2, ensure_ascii=ascii_only))
        return 0

    print(markdown_table(verdicts))
    print()
    from derivations import codegen

    changed = codegen.generate(update=not args.check)
    if changed:
        verb = "out of date" if args.check else "regenerated (changed)"
        print(f"generated code {verb}:")
        for path in changed:
            print(f"  {path}")
        return 1 if args.check else 0
    print("generated code: up to date (nothing changed)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
