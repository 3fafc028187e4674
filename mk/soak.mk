# Both Task 2-4 nodes over many replays of a bag: the same map, a fresh trajectory, flat
# memory (test/soak.test; make test runs it with 5 replays of each kind).
.PHONY: soak
SOAK_REPLAYS ?= 20

soak: setup ## replay a bag SOAK_REPLAYS (20, at least 3) times with rosbag play, then as many --loop loops; print the figures
	@rm -f $(WS)/soak_report.txt
	@$(RUN) rostest --text $(PKG) soak.test replays:=$(SOAK_REPLAYS) \
	  report:=$(WS)/soak_report.txt > $(WS)/soak.log 2>&1; \
	  cat $(WS)/soak_report.txt 2>/dev/null || echo "soak: no figures"; \
	  if grep -q 'RESULT: SUCCESS' $(WS)/soak.log; then echo "soak: passed"; \
	  else grep -A12 'Traceback\|^FAIL:\|^ERROR:' $(WS)/soak.log | head -60; \
	    echo "soak: FAILED (the log: $(WS)/soak.log)"; exit 1; fi
