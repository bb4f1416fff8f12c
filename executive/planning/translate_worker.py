"""Fast Downward's translator in a process of its own: PDDL texts in, SAS+ tasks out.

Started as ``python -m executive.planning.translate_worker`` by
:class:`executive.planning.fast_downward.Translator`. It imports only Fast Downward's
translator (not groundsym, numpy or unified-planning; its parent packages import nothing
at start-up), so it starts in a few tens of milliseconds. It serves one JSON request a
line on stdin (``{"domain", "problem"}``) and answers on a copy of stdout (``{"ok",
"sas"}`` or ``{"ok", "code", "message"}``), after a first ``{"ready": true}`` line; the
translator's own printing goes to a buffer and anything else written to stdout to
/dev/null.
"""

import contextlib
import io
import json
import os
import sys


def main() -> None:
    """Serve translation requests from stdin until it closes."""
    channel = os.fdopen(os.dup(1), "w", encoding="utf-8")
    os.dup2(os.open(os.devnull, os.O_WRONLY), 1)
    # Fast Downward's translator ships no type information.
    from fast_downward.translate import (  # type: ignore[import-untyped]
        normalize,
        options,
        pddl_parser,
    )
    from fast_downward.translate.main import pddl_to_sas  # type: ignore[import-untyped]
    from fast_downward.translate.pddl_parser import (  # type: ignore[import-untyped]
        lisp_parser,
        parsing_functions,
    )

    options.set_options(["domain.pddl", "problem.pddl"])
    channel.write(json.dumps({"ready": True}) + "\n")
    channel.flush()
    for line in sys.stdin:
        request = json.loads(line)
        log = io.StringIO()
        answer: dict[str, object]
        try:
            with contextlib.redirect_stdout(log):
                domain = lisp_parser.parse_nested_list(io.StringIO(request["domain"]))
                problem = lisp_parser.parse_nested_list(io.StringIO(request["problem"]))
                task = parsing_functions.parse_task(domain, problem)
                normalize.normalize(task)
                sas_task = pddl_to_sas(task)
            sas = io.StringIO()
            sas_task.output(sas)
            answer = {"ok": True, "sas": sas.getvalue()}
        except pddl_parser.ParseError as exc:
            answer = {"ok": False, "code": 31, "message": str(exc)}
        except (Exception, SystemExit) as exc:  # the translator exits on some bad input
            answer = {"ok": False, "code": 30, "message": str(exc) or type(exc).__name__}
        channel.write(json.dumps(answer) + "\n")
        channel.flush()


if __name__ == "__main__":
    main()
