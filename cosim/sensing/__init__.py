"""Virtual free-surface sensor chain (seed sections 5.1 and 6.2).

surface description -> :mod:`.render` (image) -> :mod:`.pipeline` (theta_surf from edges) ->
:mod:`.floatboard` (board geometry, eq. 16, level meter) -> :mod:`.smoother` (Luenberger);
:mod:`.stage` runs the chain as one coordinator stage, :mod:`.calibration` fits K of eq. 17.
"""

from cosim.sensing.calibration import (
    ChainError,
    FreeSloshingRun,
    calibrate_K,
    calibrate_K_from_model,
    chain_error,
    free_sloshing_run,
    rms_error_rad,
)
from cosim.sensing.floatboard import (
    BoardGeometry,
    BoardReading,
    FloatBoardSensor,
    LevelMeter,
    ideal_board_reading,
)
from cosim.sensing.pipeline import ImagePipeline, PipelineConfig, PipelineResult
from cosim.sensing.render import (
    ImageGeometry,
    RenderConfig,
    Renderer,
    animate,
    frames_from_hdf5,
    frames_to_hdf5,
)
from cosim.sensing.smoother import LuenbergerSmoother
from cosim.sensing.stage import (
    READING_UNITS,
    SensingConfig,
    SensingStage,
    SensorReading,
)
from cosim.sensing.surface import (
    SurfaceDescription,
    SurfaceField,
    SurfaceLine,
    SurfacePolyline,
    surface_from_model,
)

__all__ = [
    "READING_UNITS", "BoardGeometry", "BoardReading", "ChainError", "FloatBoardSensor", "FreeSloshingRun",
    "ImageGeometry", "ImagePipeline", "LevelMeter", "LuenbergerSmoother", "PipelineConfig", "PipelineResult",
    "RenderConfig", "Renderer", "SensingConfig", "SensingStage", "SensorReading", "SurfaceDescription",
    "SurfaceField", "SurfaceLine", "SurfacePolyline", "animate", "calibrate_K", "calibrate_K_from_model",
    "chain_error", "frames_from_hdf5", "frames_to_hdf5", "free_sloshing_run", "ideal_board_reading",
    "rms_error_rad", "surface_from_model",
]
