.PHONY: data
data: ## generate the built-in data (the stand-in bags) into data/ when missing
