"""The committed kernels are exactly what the symbolic derivation generates."""

from __future__ import annotations

from cosim.pendulum.codegen import C_FILE, PY_FILE, generate


def test_generated_kernels_are_in_sync_with_the_derivation() -> None:
    c_text, py_text = generate()
    assert C_FILE.read_text() == c_text, "run `python -m cosim.pendulum.codegen` and commit the result"
    assert PY_FILE.read_text() == py_text, "run `python -m cosim.pendulum.codegen` and commit the result"


def test_kernel_layout_tables_match_the_derivation() -> None:
    """The run path reads parameter names and DOF counts from the generated module and
    N_DOF (it must not import sympy): both must say what the derivation says."""
    from cosim.pendulum.derive import model_specs
    from cosim.pendulum.kernels import N_DOF, kernel_params

    specs = model_specs()
    for name in N_DOF:
        spec = specs["sp" if name == "lsp" else name]
        assert kernel_params(name) == spec.params, name
        assert N_DOF[name] == len(spec.dofs), name
