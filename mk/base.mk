# Every target that runs something in the workspace ($(RUN), rostest, ...) builds it first:
# a phony target depends on setup; a file target has setup as an order-only prerequisite
# (`| setup`), so that the workspace is built but the file is not remade because of it.
# Each such target works as the first command on a fresh clone.
.PHONY: data
data: ## generate the built-in data (the stand-in bags) into data/ when missing
