"""OpenFOAM case generation for one elliptical tank section (DESIGN section 8).

Frames: OpenFOAM (x, y, z) = tank / vehicle (y, z, x). The section is one cell thick in
OpenFOAM z (the slab, ``empty`` front and back), centred on z = 0, so the mesh origin is the
tank centre (the roll terms of ``tabulatedAccelerationSource`` act about it).

Mesh: an axis-aligned Cartesian block of square cells over the bounding box (``blockMesh``),
the cells whose centre lies inside the ellipse kept (a ``cellSet`` written here, cell order of
a single hex block is x fastest) and ``subsetMesh -patch walls``: staircase walls, every cell
square and axis-aligned (the build's ``fvc::reconstruct`` defect, DESIGN section 8).

Fill by area: the liquid volume fraction is set cell by cell (a level z_s with partial cells
cut horizontally) so that the liquid area equals ``fill * pi a b`` exactly: the liquid mass is
the tank's, whatever the staircase area error.

Lockstep (DESIGN section 8): ``systemCall`` (writeCalls, adjustableRunTime every macro step)
runs ``<sync>/barrier.sh``: it says ``ready`` on the FIFO ``<sync>/to_py`` and blocks on
``<sync>/to_of`` for ``go``. ``<sync>`` is a new folder ``sync/<id>`` at every solver launch:
a barrier left waiting by a killed solver (its ``go`` reader, its abort timer) holds the old
FIFOs and can neither take the next solver's ``go`` nor stop it. During the barrier the
coordinator writes the next acceleration table ``constant/accel<k%2>.dat`` and
``system/fvOptions.<k%2>``; ``timeActivatedFileUpdate`` (listed after the barrier) copies the
latter onto ``system/fvOptions`` in the same time step, so the re-read happens without lag
(``fileModificationSkew 0``; the table is only re-read when its file name changes, hence the
two alternating names).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

HEADER = """FoamFile
{{
    version 2.0;
    format ascii;
    class {cls};
    object {obj};
}}
"""


def foam_file(path: Path, cls: str, obj: str, body: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp~")
    tmp.write_text(HEADER.format(cls=cls, obj=obj) + body)
    tmp.replace(path)


@dataclass(frozen=True)
class CaseSpec:
    """What the case needs: geometry (tank axes, m), liquid, mesh and run controls."""

    a_m: float
    b_m: float
    fill: float
    rho_liquid: float
    nu_liquid: float
    rho_gas: float
    nu_gas: float
    g: float
    cell_size_m: float
    macro_step_s: float
    write_interval_s: float
    max_time_s: float
    n_procs: int
    max_co: float
    max_alpha_co: float
    slab_m: float

    @property
    def n_half(self) -> tuple[int, int]:
        h = self.cell_size_m
        return math.ceil(self.a_m / h) + 1, math.ceil(self.b_m / h) + 1


def block_cell_centres(spec: CaseSpec) -> tuple[np.ndarray, np.ndarray]:
    """Cell centres (x, y) of the full block in blockMesh order (x fastest)."""
    nx, ny = spec.n_half
    h = spec.cell_size_m
    xc = (np.arange(2 * nx) - nx + 0.5) * h
    yc = (np.arange(2 * ny) - ny + 0.5) * h
    X, Y = np.meshgrid(xc, yc)  # row j (y), column i (x): ravel gives x fastest
    return X.ravel(), Y.ravel()


def inside_mask(spec: CaseSpec, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    return (x / spec.a_m) ** 2 + (y / spec.b_m) ** 2 < 1.0


def alpha_for_fill(spec: CaseSpec, yc: np.ndarray) -> tuple[np.ndarray, float]:
    """Liquid fraction per kept cell (centre heights ``yc``) and the level z_s [m] that gives
    the liquid area ``fill * pi a b`` (partial cells cut horizontally)."""
    h = spec.cell_size_m
    target = spec.fill * math.pi * spec.a_m * spec.b_m / (h * h)  # in cells

    def frac(zs: float) -> np.ndarray:
        return np.clip((zs - (yc - 0.5 * h)) / h, 0.0, 1.0)

    lo, hi = float(yc.min() - h), float(yc.max() + h)
    if target >= yc.size:
        raise ValueError(f"fill {spec.fill}: the staircase mesh holds only {yc.size} cells of liquid")
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if frac(mid).sum() < target:
            lo = mid
        else:
            hi = mid
    zs = 0.5 * (lo + hi)
    return frac(zs), zs


def snap_to_centre(spec: CaseSpec, v: float) -> float:
    h = spec.cell_size_m
    return (math.floor(v / h) + 0.5) * h


def accel_table(t0: float, t1: float, a0: np.ndarray, a1: np.ndarray) -> str:
    """Table for ``tabulated6DoFAcceleration``: rows (t ((ax ay az) (wx wy wz) (dwx dwy dwz))),
    OpenFOAM axes. The spline (Catmull-Rom) through these knots is exactly linear from (t0, a0)
    to (t1, a1): the extra knots continue the line, and the table runs far beyond t1 (a time
    beyond the table is fatal) along the same line."""
    a0, a1 = np.asarray(a0, float), np.asarray(a1, float)
    dt = t1 - t0
    rows = []
    for j in (-2, -1, 0, 1, 2, 3, 4):
        rows.append((t0 + j * dt, a0 + j * (a1 - a0)))
    rows.append((t0 + 1e6 * dt, a0 + 1e6 * (a1 - a0)))  # far extension of the line

    def vec(v: np.ndarray) -> str:
        return "(" + " ".join(f"{x:.17g}" for x in v) + ")"

    lines = [f"({t:.17g} ({vec(v[0:3])} {vec(v[3:6])} {vec(v[6:9])}))" for t, v in rows]
    return "(\n" + "\n".join(lines) + "\n)\n"


def fv_options(table_path: Path) -> str:
    return f"""
tankMotion
{{
    type            tabulatedAccelerationSource;
    active          yes;
    selectionMode   all;
    timeDataFileName "{table_path}";
    tabulatedAccelerationSourceCoeffs
    {{
        timeDataFileName "{table_path}";
    }}
}}
"""


def control_dict(spec: CaseSpec, case: Path, start_time: float, first_dt: float, surface_every: int = 1,
                 sync: Path | None = None) -> str:
    """controlDict of a launch at ``start_time``; ``sync``: the launch's barrier folder."""
    sync = sync or case / "sync"
    H = spec.macro_step_s
    n = math.ceil(spec.max_time_s / H) + 2
    entries = "\n".join(f"        ({k * H:.12g} \"{case}/system/fvOptions.{k % 2}\")" for k in range(n))
    return f"""
application     interFoam;
startFrom       startTime;
startTime       {start_time:.12g};
stopAt          endTime;
endTime         {spec.max_time_s + 0.5 * H:.12g};
deltaT          {first_dt:.12g};
writeControl    adjustableRunTime;
writeInterval   {spec.write_interval_s:.12g};
purgeWrite      0;
writeFormat     binary;
writePrecision  17;
writeCompression off;
timeFormat      general;
timePrecision   12;
runTimeModifiable true;
adjustTimeStep  yes;
maxCo           {spec.max_co:g};
maxAlphaCo      {spec.max_alpha_co:g};
maxDeltaT       {H:.12g};

OptimisationSwitches
{{
    fileModificationSkew 0;
    fileModificationChecking timeStamp;
}}

functions
{{
    forces
    {{
        type            forces;
        libs            ("libforces.so");
        patches         (walls);
        rho             rho;
        p               p;
        U               U;
        CofR            (0 0 0);
        executeControl  timeStep;
        executeInterval 1;
        writeControl    timeStep;
        writeInterval   1;
        log             off;
    }}
    surfaces
    {{
        type            surfaces;
        libs            ("libsampling.so");
        writeControl    adjustableRunTime;
        writeInterval   {H * surface_every:.12g};
        surfaceFormat   raw;
        fields          (alpha.water);
        interpolationScheme cellPoint;
        surfaces
        (
            freeSurface
            {{
                type        isoSurfaceTopo;
                isoField    alpha.water;
                isoValue    0.5;
                interpolate true;
            }}
        );
    }}
    barrier
    {{
        type            systemCall;
        libs            ("libutilityFunctionObjects.so");
        executeControl  adjustableRunTime;
        executeInterval {H:.12g};
        writeControl    adjustableRunTime;
        writeInterval   {H:.12g};
        executeCalls    ();
        writeCalls      ("{sync}/barrier.sh");
        endCalls        ();
    }}
    stop
    {{
        type            abort;
        libs            ("libutilityFunctionObjects.so");
        file            "{sync}/abort";
        action          noWriteNow;
    }}
    fileUpdate
    {{
        type            timeActivatedFileUpdate;
        libs            ("libutilityFunctionObjects.so");
        writeControl    timeStep;
        writeInterval   1;
        fileToUpdate    "{case}/system/fvOptions";
        timeVsFile
        (
{entries}
        );
    }}
}}
"""


FV_SCHEMES = """
ddtSchemes { default Euler; }
gradSchemes { default Gauss linear; }
divSchemes
{
    div(rhoPhi,U)   Gauss linearUpwind grad(U);
    div(phi,alpha)  Gauss vanLeer;
    div(phirb,alpha) Gauss linear;
    div(((rho*nuEff)*dev2(T(grad(U))))) Gauss linear;
}
laplacianSchemes { default Gauss linear corrected; }
interpolationSchemes { default linear; }
snGradSchemes { default corrected; }
"""


def fv_solution(pref: tuple[float, float]) -> str:
    return f"""
solvers
{{
    "alpha.water.*"
    {{
        nAlphaCorr      2;
        nAlphaSubCycles 1;
        cAlpha          1;
        MULESCorr       yes;
        nLimiterIter    3;
        solver          smoothSolver;
        smoother        symGaussSeidel;
        tolerance       1e-8;
        relTol          0;
    }}
    "pcorr.*"
    {{
        solver          PCG;
        preconditioner  DIC;
        tolerance       1e-5;
        relTol          0;
    }}
    p_rgh
    {{
        solver          GAMG;
        smoother        DIC;
        tolerance       1e-7;
        relTol          0.05;
        maxIter         30;
    }}
    p_rghFinal
    {{
        $p_rgh;
        relTol          0;
    }}
    "(U|UFinal)"
    {{
        solver          smoothSolver;
        smoother        symGaussSeidel;
        tolerance       1e-8;
        relTol          0;
    }}
}}

PIMPLE
{{
    momentumPredictor no;
    nOuterCorrectors 1;
    nCorrectors     3;
    nNonOrthogonalCorrectors 0;
    pRefPoint       ({pref[0]:.12g} {pref[1]:.12g} 0);
    pRefValue       0;
}}

relaxationFactors {{ equations {{ ".*" 1; }} }}
"""


def transport_properties(spec: CaseSpec) -> str:
    return f"""
phases (water air);
water {{ transportModel Newtonian; nu {spec.nu_liquid:.9g}; rho {spec.rho_liquid:.9g}; }}
air   {{ transportModel Newtonian; nu {spec.nu_gas:.9g}; rho {spec.rho_gas:.9g}; }}
sigma 0;
"""


def block_mesh_dict(spec: CaseSpec) -> str:
    nx, ny = spec.n_half
    h = spec.cell_size_m
    X, Y, Z = nx * h, ny * h, 0.5 * spec.slab_m
    back, front = (" ".join(f"({x:.12g} {y:.12g} {z:.12g})" for x, y in ((-X, -Y), (X, -Y), (X, Y), (-X, Y)))
                   for z in (-Z, Z))
    return f"""
convertToMeters 1;
vertices
(
    {back}
    {front}
);
blocks ( hex (0 1 2 3 4 5 6 7) ({2 * nx} {2 * ny} 1) simpleGrading (1 1 1) );
edges ();
boundary
(
    walls {{ type wall; faces ( (3 7 6 2) (0 4 7 3) (2 6 5 1) (1 5 4 0) ); }}
    frontAndBack {{ type empty; faces ( (0 3 2 1) (4 5 6 7) ); }}
);
mergePatchPairs ();
"""


def decompose_par_dict(n: int) -> str:
    return f"""
numberOfSubdomains {n};
method simple;
simpleCoeffs {{ n ({n} 1 1); delta 0.001; }}
"""


def field_body(dims: str, internal: str, walls: str) -> str:
    return f"""
dimensions {dims};
internalField {internal};
boundaryField
{{
    walls {{ {walls} }}
    frontAndBack {{ type empty; }}
}}
"""


def nonuniform_scalar(values: np.ndarray) -> str:
    return "nonuniform List<scalar>\n" + f"{values.size}\n(\n" + "\n".join(f"{v:.17g}" for v in values) + "\n)"


BARRIER = """#!/bin/bash
# Lockstep barrier (systemCall writeCalls, runs at every macro time): say 'ready' to the
# coordinator, then wait for 'go'. Anything else, or no word within the idle timeout (the
# coordinator died), asks the abort function object to stop the solver. systemCall runs on
# every MPI rank in this build: only rank 0 talks, the others wait in the next reduction.
# It waits in 1 s slices and gives up once its folder is gone (a later launch replaced it:
# its solver was killed), so a killed run leaves no barrier waiting for ten minutes.
[ "${{OMPI_COMM_WORLD_RANK:-${{PMI_RANK:-0}}}}" = "0" ] || exit 0
exec 4<>"{sync}/to_py" 3<>"{sync}/to_of" || exit 1
printf 'ready\\n' >&4
for ((waited = 0; waited < {idle:d}; waited++)); do
    if read -t 1 -u 3 cmd; then
        [ "$cmd" = "go" ] && exit 0
        break
    fi
    [ -p "{sync}/to_of" ] || exit 0
done
touch "{sync}/abort"
exit 0
"""
