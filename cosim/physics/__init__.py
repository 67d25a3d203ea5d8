"""The liquid in the elliptical tank: its geometry (:mod:`~cosim.physics.tank`), the linear
sloshing modes at rest and under a tilt (:mod:`~cosim.physics.modal`,
:mod:`~cosim.physics.modal_tilted`), and the modal model built from them
(:mod:`~cosim.physics.modal_model`). The pendulum models are :mod:`cosim.pendulum`."""
