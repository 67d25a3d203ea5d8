"""The committed kernels are exactly what the symbolic derivation generates."""

from __future__ import annotations

from cosim.pendulum.codegen import C_FILE, PY_FILE, generate


def test_generated_kernels_are_in_sync_with_the_derivation() -> None:
    c_text, py_text = generate()
    assert C_FILE.read_text() == c_text, "run `python -m cosim.pendulum.codegen` and commit the result"
    assert PY_FILE.read_text() == py_text, "run `python -m cosim.pendulum.codegen` and commit the result"
