"""Coverage-guided fuzzing of one reader with atheris (libFuzzer): ``make fuzz`` runs it
for every reader. Usage:

    python tests/fuzz/fuzz_readers.py READER [libFuzzer options] WORK_CORPUS SEED_CORPUS

New interesting inputs go to WORK_CORPUS (``.fuzz/READER``, not in the repository); the
seed corpus is ``tests/fuzz/corpus/READER``. A crash leaves the input in ``crash-*`` and
fails the run.
"""

from __future__ import annotations

import sys
from pathlib import Path

import atheris

sys.path.insert(0, str(Path(__file__).resolve().parent))

with atheris.instrument_imports(include=["paretoswarm"]):
    import paretoswarm.formats  # noqa: F401
    import paretoswarm.plan  # noqa: F401
    import paretoswarm.scenario  # noqa: F401
    import paretoswarm.validate  # noqa: F401

from harness import READERS, Workspace, run_one  # noqa: E402


def main() -> None:
    if len(sys.argv) < 2 or sys.argv[1] not in READERS:
        sys.exit(f"usage: fuzz_readers.py {{{','.join(READERS)}}} [libFuzzer options] [corpus folders]")
    reader = sys.argv.pop(1)
    ws = Workspace()

    def one_input(data: bytes) -> None:
        run_one(ws, reader, data)

    atheris.Setup(sys.argv, one_input)
    atheris.Fuzz()


if __name__ == "__main__":
    main()
