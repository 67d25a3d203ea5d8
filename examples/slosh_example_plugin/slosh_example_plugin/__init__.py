"""An example slosh-cosim plugin: a fluid backend and an observer from another package."""
