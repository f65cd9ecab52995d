"""Write the synthetic elevation model and rock map that ``synthetic_site_dem.yaml`` uses.

``python worlds/make_synthetic_dem.py`` writes ``worlds/synthetic_site_dem.tif`` (a GeoTIFF,
float32 heights in metres, 96 × 64 pixels of 0.5 m) and ``worlds/synthetic_site_rocks.csv``.
The heights are invented, not a real site: a plane rising 3 cm per metre east and falling
2 cm per metre north (2.07°) about BASE_M, with a Gaussian bump 1 m high, σ 3.5 m. The CRS is
the Moon's equirectangular projection of the IAU 2015 sphere (``IAU_2015:30110``, PROJ's
IAU catalogue), the raster centred near the Apollo 14 site's map coordinates. Needs the
``terrain`` extra (rasterio). ``tests/test_terrain_dem.py`` checks that the shipped files
are what this writes.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

CRS = "IAU_2015:30110"
CENTRE_EN = (-529_800.0, -110_500.0)  # easting, northing of the raster's centre, m
PIXEL_M = 0.5
COLUMNS, ROWS = 96, 64
BASE_M = -1900.0  # the height at the centre without the bump, m
GRADIENT = (0.03, -0.02)  # dz/d(easting), dz/d(northing)
BUMP_HEIGHT_M, BUMP_SIGMA_M = 1.0, 3.5
BUMP_EN = (CENTRE_EN[0], CENTRE_EN[1] + 2.0)  # the bump's top, easting and northing, m
#: Rocks as easting, northing and radius, m (a rock map is in the DEM's map coordinates).
ROCKS = (
    (-529_805.0, -110_498.0, 0.3),
    (-529_790.0, -110_510.0, 0.25),
    (-529_812.0, -110_490.0, 0.4),
)
HERE = Path(__file__).resolve().parent


def height(east: NDArray[np.float64], north: NDArray[np.float64]) -> NDArray[np.float64]:
    """Return the synthetic height at map coordinates (easting, northing), m."""
    de, dn = east - CENTRE_EN[0], north - CENTRE_EN[1]
    r2 = (east - BUMP_EN[0]) ** 2 + (north - BUMP_EN[1]) ** 2
    bump = BUMP_HEIGHT_M * np.exp(-r2 / (2 * BUMP_SIGMA_M**2))
    return BASE_M + GRADIENT[0] * de + GRADIENT[1] * dn + bump


def main(folder: Path = HERE) -> None:
    """Write the GeoTIFF and the rock map into ``folder``."""
    import rasterio
    from rasterio.transform import from_origin

    left = CENTRE_EN[0] - COLUMNS * PIXEL_M / 2
    top = CENTRE_EN[1] + ROWS * PIXEL_M / 2
    east = left + (np.arange(COLUMNS) + 0.5) * PIXEL_M  # pixel centres
    north = top - (np.arange(ROWS) + 0.5) * PIXEL_M
    heights = height(*np.meshgrid(east, north)).astype(np.float32)
    profile = {
        "driver": "GTiff",
        "width": COLUMNS,
        "height": ROWS,
        "count": 1,
        "dtype": "float32",
        "crs": CRS,
        "transform": from_origin(left, top, PIXEL_M, PIXEL_M),
        "compress": "deflate",
        "predictor": 3,
    }
    with rasterio.open(folder / "synthetic_site_dem.tif", "w", **profile) as dataset:
        dataset.write(heights, 1)
        dataset.set_band_unit(1, "metre")
    lines = [
        "# Synthetic rocks on synthetic_site_dem.tif (make_synthetic_dem.py), m",
        "easting_m,northing_m,radius_m",
        *(f"{e:.2f},{n:.2f},{r:.2f}" for e, n, r in ROCKS),
    ]
    (folder / "synthetic_site_rocks.csv").write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else HERE)
