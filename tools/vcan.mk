# `owmr vcan`: the CAN bus runner (docs/vcan.md). Its own tests, and the
# start-up and AF_CAN figures of `make bench-vcan`.

VCAN_RUN := $(VENV)/bin/owmr vcan

.PHONY: vcan-cache suite-vcan bench-vcan
SUITES += vcan

# The guest's kernel and initramfs, built once into the user's cache (a no-op
# where they are cached, or where the native path needs none).
vcan-cache: | setup-venv
	@$(PY) -m owmr.vcan --prepare >/dev/null

# From outside: exit codes, streams, files, timeout (several guests at once),
# and a bus session reached by separate exec and shell clients.
# Inside one guest with three buses: frames, can-utils, isolation, LCM, and the
# native path (the guest's kernel has SocketCAN).
suite-vcan: vcan-cache | setup-venv
	@s=0; \
	$(PY) -m pytest -q -m bus tests/tools/test_vcan.py tests/tools/test_vcan_session.py tests/loop/test_bus_doc.py::test_session_recipe $(call PYTEST_REPORT,vcan-host) $(PYTEST_ARGS) || s=1; \
	$(VCAN_RUN) --buses 3 --timeout 900 -- $(PY) -m pytest -q -m bus tests/tools/vcan_guest $(call PYTEST_REPORT,vcan-guest) $(PYTEST_ARGS) || s=1; \
	exit $$s

bench-vcan: vcan-cache | setup-venv
	@$(PY) tools/bench_vcan.py
