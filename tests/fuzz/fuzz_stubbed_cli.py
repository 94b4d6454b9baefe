"""Run the CLI in a child process with its expensive parts replaced by canned results.

``python fuzz_stubbed_cli.py ARGS...`` runs ``taskcentric ARGS...`` (and
``--batch FILE`` every command line of a JSON list, printing each one's exit
code and output as JSON) with the
renderer faked, ``toc.api.optimize`` and ``toc.api.evaluate`` returning made-up
results at once, and the sweep's jobs finishing at once: the command then
writes its outputs as it would after real work. The output tests run it under
a file-size limit (a disk that fills up) and with unwritable paths.
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))


def install() -> None:
    import mujoco
    import numpy as np
    from fuzz_fixtures import make_result
    from fuzz_harness import FakeRenderer

    from taskcentric.toc import api, sweep
    from taskcentric.toc.montecarlo import MonteCarloResult

    mujoco.Renderer = FakeRenderer  # type: ignore[misc]

    def optimize(task, env="bed", **kw):
        return make_result(task=str(task), env=str(env))

    def evaluate(result, *, trials=200, **kw):
        return MonteCarloResult(0.5, 0.75, 0.1, trials, np.zeros(trials, bool),
                                np.full(trials, 0.75))

    def run_jobs(jobs, workers=1, scheduler=None, fn=None):
        for key, job in jobs.items():
            yield key, make_result(task=job.get("task", "wiping_mouth"),
                                   env=job.get("env", "bed"))

    api.optimize = optimize
    api.evaluate = evaluate
    sweep.run_jobs = run_jobs


def batch(argvs: list[list[str]]) -> list[dict]:
    """Run several command lines in this process; exit code, stdout and stderr of each."""
    import contextlib
    import io

    from taskcentric.cli import main

    out = []
    for argv in argvs:
        so, se = io.StringIO(), io.StringIO()
        with contextlib.redirect_stdout(so), contextlib.redirect_stderr(se):
            try:
                code = main(argv)
            except SystemExit as e:
                code = e.code if isinstance(e.code, int) else 1
            except BaseException as e:  # noqa: BLE001 - reported, not raised
                import traceback

                se.write("Traceback (most recent call last):\n" + "".join(
                    traceback.format_exception(e)))
                code = -1
        out.append({"argv": argv, "code": code, "stdout": so.getvalue(),
                    "stderr": se.getvalue()})
    return out


if __name__ == "__main__":
    install()
    if sys.argv[1:2] == ["--batch"]:  # --batch FILE: a JSON list of argv lists
        import json

        print(json.dumps(batch(json.loads(Path(sys.argv[2]).read_text()))))
        sys.exit(0)
    from taskcentric.cli import main

    sys.exit(main(sys.argv[1:]))
