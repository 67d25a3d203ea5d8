"""Virtual free-surface sensor chain (seed sections 5.1 and 6.2).

surface description -> :mod:`.render` (image) -> :mod:`.pipeline` (theta_surf from edges) ->
:mod:`.floatboard` (board geometry, eq. 16, level meter) -> :mod:`.smoother` (Luenberger);
:mod:`.stage` runs the chain as one coordinator stage, :mod:`.calibration` fits K of eq. 17,
:mod:`.config` holds its settings and :mod:`.board_modes` what the board sees of each mode.

The names below are loaded on first use (``from cosim.sensing import X`` imports X's module
only), so that reading a scenario does not import OpenCV or SciPy's signal stack.
"""

from __future__ import annotations

from cosim.common.lazy import lazy_attributes

_WHERE = {
    "ChainError": "calibration", "FreeSloshingRun": "calibration", "least_squares_K": "calibration",
    "calibrate_K_from_model": "calibration", "chain_error": "calibration", "free_sloshing_run": "calibration",
    "rms_error_rad": "calibration",
    "BoardGeometry": "floatboard", "BoardReading": "floatboard", "FloatBoardSensor": "floatboard",
    "LevelMeter": "floatboard", "ideal_board_reading": "floatboard",
    "ImagePipeline": "pipeline", "PipelineConfig": "pipeline", "PipelineResult": "pipeline",
    "ImageGeometry": "render", "RenderConfig": "render", "Renderer": "render", "animate": "render",
    "frames_from_hdf5": "render", "frames_to_hdf5": "render",
    "LuenbergerSmoother": "smoother",
    "SensingConfig": "config",
    "READING_UNITS": "stage", "SensingStage": "stage", "SensorReading": "stage",
    "SurfaceDescription": "surface", "SurfaceField": "surface", "SurfaceLine": "surface",
    "SurfacePolyline": "surface", "surface_from_model": "surface",
}

__all__ = sorted(_WHERE)

__getattr__ = lazy_attributes(__name__, {k: f"cosim.sensing.{v}" for k, v in _WHERE.items()})
