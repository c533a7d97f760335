"""The fuzzing suite's tests run the harnesses `make fuzz-build` builds; they
are collected only inside `make suite-fuzz`, which says how to run them
(OWMR_FUZZ_RUN, OWMR_FUZZ_NAMES), never by the plain pytest suite."""

import os

collect_ignore_glob = [] if os.environ.get("OWMR_FUZZ_RUN") else ["test_*.py"]
