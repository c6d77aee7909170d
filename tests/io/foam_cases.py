"""A small OpenFOAM case written out explicitly (no #codeStream, so it runs as root): the lid-driven cavity with icoFoam."""

import os
import subprocess
from pathlib import Path

HEADER = """FoamFile
{{
    version 2.0;
    format ascii;
    class {cls};
    object {obj};
}}
"""

BLOCK_MESH = """convertToMeters 0.1;
vertices ( (0 0 0) (1 0 0) (1 1 0) (0 1 0) (0 0 0.1) (1 0 0.1) (1 1 0.1) (0 1 0.1) );
blocks ( hex (0 1 2 3 4 5 6 7) ({n} {n} 1) simpleGrading (1 1 1) );
edges ();
boundary
(
    movingWall {{ type wall; faces ( (3 7 6 2) ); }}
    fixedWalls {{ type wall; faces ( (0 4 7 3) (2 6 5 1) (1 5 4 0) ); }}
    frontAndBack {{ type empty; faces ( (0 3 2 1) (4 5 6 7) ); }}
);
mergePatchPairs ();
"""

CONTROL = """application icoFoam;
startFrom startTime; startTime 0; stopAt endTime; endTime {end}; deltaT 0.005;
writeControl timeStep; writeInterval {every}; purgeWrite 0; writeFormat {fmt}; writePrecision 12;
writeCompression off; timeFormat general; timePrecision 6; runTimeModifiable false;
"""

SCHEMES = """ddtSchemes { default Euler; }
gradSchemes { default Gauss linear; grad(p) Gauss linear; }
divSchemes { default none; div(phi,U) Gauss linear; }
laplacianSchemes { default Gauss linear orthogonal; }
interpolationSchemes { default linear; }
snGradSchemes { default orthogonal; }
"""

SOLUTION = """solvers
{
    p { solver PCG; preconditioner DIC; tolerance 1e-06; relTol 0.05; }
    pFinal { $p; relTol 0; }
    U { solver smoothSolver; smoother symGaussSeidel; tolerance 1e-05; relTol 0; }
}
PISO { nCorrectors 2; nNonOrthogonalCorrectors 0; pRefCell 0; pRefValue 0; }
"""

U0 = """dimensions [0 1 -1 0 0 0 0];
internalField uniform (0 0 0);
boundaryField
{
    movingWall { type fixedValue; value uniform (1 0 0); }
    fixedWalls { type noSlip; }
    frontAndBack { type empty; }
}
"""

P0 = """dimensions [0 2 -2 0 0 0 0];
internalField uniform 0;
boundaryField
{
    movingWall { type zeroGradient; }
    fixedWalls { type zeroGradient; }
    frontAndBack { type empty; }
}
"""


def foam_env():
    env = dict(os.environ)
    env.setdefault("FOAM_ETC", "/usr/share/openfoam/etc")
    env.setdefault("WM_PROJECT_DIR", "/usr/share/openfoam")
    return env


def write_cavity(case: Path, n=8, end=0.02, every=2, fmt="ascii"):
    """Write the cavity case's dictionaries (nu = 0.01 m^2/s, lid speed 1 m/s)."""
    files = {
        "system/blockMeshDict": ("dictionary", "blockMeshDict", BLOCK_MESH.format(n=n)),
        "system/controlDict": ("dictionary", "controlDict", CONTROL.format(end=end, every=every, fmt=fmt)),
        "system/fvSchemes": ("dictionary", "fvSchemes", SCHEMES),
        "system/fvSolution": ("dictionary", "fvSolution", SOLUTION),
        "constant/transportProperties": ("dictionary", "transportProperties", "nu [0 2 -1 0 0 0 0] 0.01;\n"),
        "0/U": ("volVectorField", "U", U0),
        "0/p": ("volScalarField", "p", P0),
    }
    for rel, (cls, obj, body) in files.items():
        path = case / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(HEADER.format(cls=cls, obj=obj) + body)
    return case


def run(case: Path, *command):
    """Run an OpenFOAM command in the case; raises with its log on failure."""
    out = subprocess.run(list(command) + ["-case", str(case)], capture_output=True, text=True, env=foam_env(), timeout=300)
    if out.returncode != 0:
        raise RuntimeError(f"{' '.join(command)} failed:\n{out.stdout[-2000:]}\n{out.stderr[-2000:]}")
    return out.stdout
