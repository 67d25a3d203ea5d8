"""What every layer shares: errors, YAML reading, the cache folder and on-disk memoisation,
lazily loaded package attributes, small linear algebra, plugin loading, and the run state of
stateful stages (:mod:`cosim.common.state`). Imports nothing else of the project."""
